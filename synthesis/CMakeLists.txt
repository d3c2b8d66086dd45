# etsdre::synthesis — game Riccati solvers, SDRE H-infinity tracking law, event trigger,
# closed-loop simulation, scenarios, parameter tuning (NLopt, Ipopt).
etsdre_add_module(NAME synthesis DIR synthesis
  DEPS etsdre::models Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_DEPS ${LAPACK_LIBRARIES} NLopt::nlopt PkgConfig::IPOPT)
