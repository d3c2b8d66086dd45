# synthesis/ in layers, one library each; each links only what it uses (docs/architecture.md).
#   common     ParallelFor, seeding, parameter draws
#   riccati    game CARE (Schur, Newton), structured tracking solve, gamma*, Lyapunov/Sylvester
#   control    tracking form, reference exosystems, SDRE H-inf law, event trigger
#   simulation integrator, closed loop
#   scenario   YAML scenarios -> typed specs and built loops
#   tuning     parameter search (NLopt, Ipopt), Pareto fronts
etsdre_add_module(NAME common DIR synthesis/common
  DEPS etsdre::models Threads::Threads)
if(ETSDRE_MPI AND NOT "common" IN_LIST ETSDRE_IMPORT_MODULES)
  target_compile_definitions(etsdre_common PRIVATE ETSDRE_HAVE_MPI)
  target_link_libraries(etsdre_common PRIVATE MPI::MPI_C)
endif()
etsdre_add_module(NAME riccati DIR synthesis/riccati
  DEPS Eigen3::Eigen
  PRIVATE_DEPS ${LAPACK_LIBRARIES})
etsdre_add_module(NAME control DIR synthesis/control
  DEPS etsdre::riccati etsdre::models Eigen3::Eigen)
etsdre_add_module(NAME simulation DIR synthesis/simulation
  DEPS etsdre::control etsdre::models Eigen3::Eigen)
etsdre_add_module(NAME scenario DIR synthesis/scenario
  DEPS etsdre::simulation etsdre::control etsdre::riccati etsdre::models yaml-cpp)
etsdre_add_module(NAME tuning DIR synthesis/tuning
  DEPS etsdre::scenario etsdre::simulation etsdre::common yaml-cpp
  PRIVATE_DEPS NLopt::nlopt PkgConfig::IPOPT)
# Everything above, for users who want the whole layer.
add_library(etsdre_synthesis INTERFACE)
add_library(etsdre::synthesis ALIAS etsdre_synthesis)
set_target_properties(etsdre_synthesis PROPERTIES EXPORT_NAME synthesis)
target_link_libraries(etsdre_synthesis INTERFACE etsdre::common etsdre::riccati etsdre::control
  etsdre::simulation etsdre::scenario etsdre::tuning)
install(TARGETS etsdre_synthesis EXPORT etsdreTargets)
