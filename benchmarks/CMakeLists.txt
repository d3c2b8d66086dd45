# One Google Benchmark program per benchmarks/*_benchmark.cc (not run by ctest).
find_library(SLICOT_LIBRARY slicot REQUIRED)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_benchmark.cc)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_options(${name} PRIVATE ${ETSDRE_WARNINGS})
  target_link_libraries(${name} PRIVATE etsdre::verify etsdre::synthesis etsdre::models
    benchmark::benchmark ${SLICOT_LIBRARY} ${LAPACK_LIBRARIES})
endforeach()
