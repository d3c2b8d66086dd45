# etsdre::verify — Lyapunov candidates (Ceres fits), level-set search (Ipopt/NLopt),
# region-of-attraction validation by simulation, Monte Carlo robustness.
etsdre_add_module(NAME verify DIR verify
  DEPS etsdre::synthesis etsdre::models Ceres::ceres
  PRIVATE_DEPS NLopt::nlopt PkgConfig::IPOPT ${LAPACK_LIBRARIES})
