# etsdre::paper — the paper's experiments as a library (reproduce.h) and the numbers the paper
# prints (paper_values.yaml, installed beside the scenarios). `etsdre reproduce-paper` links it.
etsdre_add_module(NAME paper DIR benchmarks/paper
  DEPS etsdre::montecarlo etsdre::scenario etsdre::simulation etsdre::control etsdre::riccati
    etsdre::common etsdre::models
  PRIVATE_DEPS yaml-cpp)
install(FILES paper_values.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/etsdre/benchmarks/paper)
