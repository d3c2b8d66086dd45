# One GoogleTest executable per tests/*_test.cc, discovered by ctest.
include(GoogleTest)
find_library(SLICOT_LIBRARY slicot REQUIRED)
# Shared helpers, compiled once.
add_library(etsdre_test_utilities STATIC test_utilities.cc)
target_link_libraries(etsdre_test_utilities PUBLIC etsdre::models Eigen3::Eigen)
target_include_directories(etsdre_test_utilities PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The test programs' own files plain under ETSDRE_SANITIZE_TESTS=OFF (after the global -fsanitize).
if(ETSDRE_SANITIZE AND NOT ETSDRE_SANITIZE_TESTS)
  set(test_flags -fno-sanitize=all)
endif()
# ETSDRE_TESTS_PCH: the test programs' precompiled header, and the launcher ccache needs for it.
if(ETSDRE_TESTS_PCH AND NOT ETSDRE_PCH)
  list(APPEND test_flags -Winvalid-pch)  # a precompiled header the compiler cannot use
  set(CMAKE_CXX_COMPILER_LAUNCHER ${ETSDRE_PCH_LAUNCHER})
endif()
# ETSDRE_TESTS_RELEASE_OPT (-O1) after the build type's -O3 (the last -O counts), except in the
# programs that count heap allocations (they define a macro before their first #include): "no
# allocation" is a property of the Release code, the templates they inline included.
if(ETSDRE_TESTS_RELEASE_OPT)
  set(test_opt $<$<CONFIG:Release>:${ETSDRE_TESTS_RELEASE_OPT}>)
endif()
target_compile_options(etsdre_test_utilities PRIVATE ${test_flags} ${test_opt})
file(GLOB test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
# The test programs share one precompiled header (the same flags everywhere): the first program
# that can take it builds it, the others reuse it.
set(pch_owner "")
foreach(src ${test_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  etsdre_configures_headers(configures ${src})
  if((ETSDRE_PCH OR ETSDRE_TESTS_PCH) AND NOT configures)
    if(pch_owner)
      target_precompile_headers(${name} REUSE_FROM ${pch_owner})
    else()
      target_precompile_headers(${name} PRIVATE ${ETSDRE_PCH_HEADERS} <gtest/gtest.h> <yaml-cpp/yaml.h>)
      set(pch_owner ${name})
    endif()
  endif()
  target_link_libraries(${name} PRIVATE etsdre_test_utilities)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${ETSDRE_WARNINGS} ${test_flags})
  if(NOT configures)
    target_compile_options(${name} PRIVATE ${test_opt})
  endif()
  target_compile_definitions(${name} PRIVATE
    ETSDRE_BINARY_DIR="${CMAKE_BINARY_DIR}" ETSDRE_CLI="$<TARGET_FILE:etsdre>")
  target_link_libraries(${name} PRIVATE etsdre::paper etsdre::verify etsdre::synthesis etsdre::models
    GTest::gtest_main GTest::gmock ${SLICOT_LIBRARY} ${LAPACK_LIBRARIES} NLopt::nlopt PkgConfig::IPOPT)
  add_dependencies(${name} etsdre)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
# Tests that drive whole programs (CLI, install + find_package consumer, plugins).
file(GLOB script_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*.sh)
foreach(s ${script_tests})
  get_filename_component(name ${s} NAME_WE)
  add_test(NAME script.${name} COMMAND bash ${s} ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} $<TARGET_FILE:etsdre>)
  # COST: ctest -j starts the scripts (up to 107 s each under load) before the GoogleTest cases
  # (mostly under 1 s), so that no long script is left running alone at the end.
  set_tests_properties(script.${name} PROPERTIES TIMEOUT 900 COST 1000)
endforeach()
