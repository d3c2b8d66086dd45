# One GoogleTest executable per tests/*_test.cc, discovered by ctest.
include(GoogleTest)
find_library(SLICOT_LIBRARY slicot REQUIRED)
# Shared helpers, compiled once.
add_library(etsdre_test_utilities STATIC test_utilities.cc)
target_link_libraries(etsdre_test_utilities PUBLIC etsdre::models Eigen3::Eigen)
target_include_directories(etsdre_test_utilities PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
if(ETSDRE_SANITIZE)
  # These two replace malloc, calloc, realloc and operator new to count heap allocations; a
  # sanitizer's allocator intercepts the same symbols (ASan aborts at start-up, and the counts
  # would be the sanitizer's). They prove "no allocation" only in a plain build.
  list(FILTER test_srcs EXCLUDE REGEX "(riccati_alloc|model_no_alloc)_test\\.cc$")
  message(STATUS "etsdre: ETSDRE_SANITIZE=${ETSDRE_SANITIZE}: riccati_alloc_test and "
                 "model_no_alloc_test are not built (they replace the allocator)")
endif()
foreach(src ${test_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE etsdre_test_utilities)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${ETSDRE_WARNINGS})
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
  set_tests_properties(script.${name} PROPERTIES TIMEOUT 900)
endforeach()
