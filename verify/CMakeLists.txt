# verify/ in two libraries (docs/architecture.md):
#   montecarlo  robustness against parameter draws (the paper's Fig. 6), the transient check (NLopt)
#   roa         Lyapunov candidates (Ceres fits), level sets (Ipopt/NLopt), ROA validation
etsdre_add_module(NAME montecarlo DIR verify/montecarlo
  DEPS etsdre::scenario etsdre::simulation etsdre::control etsdre::common etsdre::models
  PRIVATE_DEPS NLopt::nlopt)
etsdre_add_module(NAME roa DIR verify/roa
  DEPS etsdre::scenario etsdre::simulation etsdre::control etsdre::riccati etsdre::common
    etsdre::models yaml-cpp
  PRIVATE_DEPS Ceres::ceres NLopt::nlopt PkgConfig::IPOPT)
add_library(etsdre_verify INTERFACE)
add_library(etsdre::verify ALIAS etsdre_verify)
set_target_properties(etsdre_verify PROPERTIES EXPORT_NAME verify)
target_link_libraries(etsdre_verify INTERFACE etsdre::montecarlo etsdre::roa)
install(TARGETS etsdre_verify EXPORT etsdreTargets)
