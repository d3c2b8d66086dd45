# etsdre::models — plants in SDC form, parameter sets, the model registry and plugin loader.
etsdre_add_module(NAME models DIR models
  DEPS Eigen3::Eigen Ceres::ceres yaml-cpp ${CMAKE_DL_LIBS}
  PRIVATE_DEPS PkgConfig::GINAC)
# Shipped parameter files (the ROV's Tables I-II), for users to copy and edit.
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/data/rov.yaml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/etsdre/models)
