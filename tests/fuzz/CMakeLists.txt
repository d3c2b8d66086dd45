# libFuzzer harnesses (ETSDRE_BUILD_FUZZERS=ON, clang): each reads one input per call and must
# end with a result or the reader's bad-input exception, never a crash, a sanitizer report or
# another exception. tests/fuzz/run.sh runs each for N seconds on its seed corpus.
function(etsdre_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${ETSDRE_WARNINGS} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/apps)
  target_compile_definitions(${name} PRIVATE ETSDRE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

etsdre_add_fuzzer(scenario_fuzz scenario_fuzz.cc)
target_link_libraries(scenario_fuzz PRIVATE etsdre::scenario)
etsdre_add_fuzzer(set_override_fuzz set_override_fuzz.cc)
target_link_libraries(set_override_fuzz PRIVATE etsdre::scenario)
# The care reader belongs to the command line's library (apps/care_input.cc): compiled in alone,
# so the harness needs neither the rest of the command line nor the libraries under it.
etsdre_add_fuzzer(care_json_fuzz care_json_fuzz.cc ${CMAKE_SOURCE_DIR}/apps/care_input.cc)
target_link_libraries(care_json_fuzz PRIVATE etsdre::riccati CLI11::CLI11
  nlohmann_json::nlohmann_json)
# The plugin loader's checks on a descriptor (models/registry.h), without dlopen.
# The strict YAML reader is compiled in: the harness needs nothing else of etsdre::scenario.
etsdre_add_fuzzer(plugin_descriptor_fuzz plugin_descriptor_fuzz.cc
  ${CMAKE_SOURCE_DIR}/synthesis/scenario/strict_yaml.cc)
target_link_libraries(plugin_descriptor_fuzz PRIVATE etsdre::models yaml-cpp Eigen3::Eigen)
