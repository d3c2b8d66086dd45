# etsdre::models — plants in SDC form, parameter sets, the model registry and plugin loader.
etsdre_add_module(NAME models DIR models
  DEPS Eigen3::Eigen Ceres::ceres yaml-cpp ${CMAKE_DL_LIBS})
