cmake_minimum_required(VERSION 3.20)
project(etsdre VERSION 0.1.0 DESCRIPTION "Event-triggered SDRE H-infinity tracking control" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ETSDRE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ETSDRE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(BUILD_SHARED_LIBS "Build shared libraries (needed for model plugins)" ON)
# Sanitizers for every target, e.g. -DETSDRE_SANITIZE=address,undefined (clang or gcc;
# docs/architecture.md, "Sanitizers and fuzzing"). A report aborts the program.
set(ETSDRE_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list for every target (empty: none)")
# Library modules compiled without the sanitizers and the fuzzer's coverage, e.g. "riccati;control"
# (CI's fuzz stage: the readers instrumented, the numerical kernels under them plain -O1).
set(ETSDRE_SANITIZE_EXCEPT "" CACHE STRING "Library modules (models, riccati, ...) built without sanitizers")
# Library modules taken from another build of the same source instead of compiled: the shared
# library libetsdre_<module>.so of ETSDRE_IMPORT_FROM (a build directory). CI's sanitizer stage
# instruments some modules and takes the others from the Release build (docs/architecture.md).
set(ETSDRE_IMPORT_MODULES "" CACHE STRING "Library modules (models, riccati, ...) taken from ETSDRE_IMPORT_FROM")
set(ETSDRE_IMPORT_FROM "" CACHE PATH "Build directory of the same source that ETSDRE_IMPORT_MODULES come from")
if(ETSDRE_IMPORT_MODULES AND NOT IS_DIRECTORY "${ETSDRE_IMPORT_FROM}")
  message(FATAL_ERROR "ETSDRE_IMPORT_MODULES needs ETSDRE_IMPORT_FROM, a build directory")
endif()
# OFF: the GoogleTest programs' own files (tests/*_test.cc, test_utilities.cc) are compiled without
# the sanitizers and linked with their runtime, so the libraries and the command line they drive
# are checked and the test code is not (docs/architecture.md, "Sanitizers and fuzzing").
option(ETSDRE_SANITIZE_TESTS "With ETSDRE_SANITIZE: instrument the test programs' own files too" ON)
# libFuzzer harnesses under tests/fuzz (clang only). The fuzzer's coverage instrumentation goes
# to the harnesses and to the library modules in ETSDRE_FUZZ_COVERAGE (the readers they drive),
# not to the rest: the other targets get only ETSDRE_SANITIZE.
option(ETSDRE_BUILD_FUZZERS "Build the libFuzzer harnesses in tests/fuzz (clang)" OFF)
set(ETSDRE_FUZZ_COVERAGE "models;scenario" CACHE STRING
  "Library modules compiled with the fuzzer's coverage (-fsanitize=fuzzer-no-link) when ETSDRE_BUILD_FUZZERS=ON")
# Precompiled headers (cmake/EtsdrePch.cmake): off by default (a precompiled header changes gcc's
# inlining decisions in the libraries, and ccache caches such files only with the sloppiness set
# below).
option(ETSDRE_PCH "Precompiled headers for the libraries, the command line and the tests" OFF)
# The test programs' precompiled header alone (CI's Release build): the libraries and the command
# line are compiled exactly as without it (a precompiled header changes gcc's inlining decisions
# in the libraries' code, not its results: docs/architecture.md, "Continuous integration").
option(ETSDRE_TESTS_PCH "Precompiled header for the test programs only (implied by ETSDRE_PCH)" OFF)
# The test programs' own files (tests/*_test.cc, tests/test_utilities.cc) in a Release build: -O1
# instead of the build type's -O3. Their compile time is mostly the optimizer working on the
# Eigen and Riccati templates they instantiate (tests/small_dense_test.cc: 70.7 -> 49.2 CPU s);
# the libraries, the command line and the Python module keep -O3 (docs/architecture.md,
# "Continuous integration"). Empty: the build type's flags.
set(ETSDRE_TESTS_RELEASE_OPT "-O1" CACHE STRING
  "Optimization flag of the test programs' own files in Release builds (empty: the build type's)")
if(ETSDRE_SANITIZE)
  add_compile_options(-fsanitize=${ETSDRE_SANITIZE} -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ETSDRE_SANITIZE})
  add_compile_definitions(ETSDRE_SANITIZED=1)
endif()
if(ETSDRE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ETSDRE_BUILD_FUZZERS needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
endif()

include(GNUInstallDirs)
# Installed binaries find the installed libraries.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The generic (reference) BLAS and LAPACK, never whichever optimized one FindBLAS meets first:
# Debian's Ceres pulls in ATLAS, and FindBLAS then links ATLAS's libf77blas directly, whose
# kernels take different paths with the alignment of the heap block they get. Simulations run
# side by side then depend on the thread count (docs/architecture.md, "BLAS and LAPACK").
if(NOT DEFINED BLA_VENDOR)
  set(BLA_VENDOR Generic)
endif()
find_package(LAPACK REQUIRED)
message(STATUS "etsdre: LAPACK ${LAPACK_LIBRARIES}")
find_package(Ceres REQUIRED)
include(cmake/EtsdreReferenceBlas.cmake)
etsdre_drop_optimized_blas(Ceres::ceres)
etsdre_drop_optimized_blas(ceres)
find_package(NLopt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# MPI (optional): the batch layer's engine over ranks x threads (synthesis/common/mpi_engine.h,
# docs/cluster.md). Without it the batch layer runs on threads, shards and merges.
find_package(MPI COMPONENTS C)
option(ETSDRE_MPI "Build the MPI engine of the batch layer (needs MPI)" ${MPI_C_FOUND})
if(ETSDRE_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "ETSDRE_MPI is ON but CMake found no MPI (install libopenmpi-dev, or -DETSDRE_MPI=OFF)")
endif()
message(STATUS "etsdre: MPI engine ${ETSDRE_MPI}")
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# GiNaC (with CLN): parses and differentiates the formulas of expression models.
pkg_check_modules(GINAC REQUIRED IMPORTED_TARGET ginac)

# Public headers are included as <etsdre/<module>/<file>.h>. In the build tree this
# prefix is a directory of symbolic links to the source folders; installed, it is a copy.
set(ETSDRE_BUILD_INCLUDE ${CMAKE_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${ETSDRE_BUILD_INCLUDE}/etsdre)
foreach(module models synthesis verify benchmarks)
  if(NOT EXISTS ${ETSDRE_BUILD_INCLUDE}/etsdre/${module})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${module} ${ETSDRE_BUILD_INCLUDE}/etsdre/${module} SYMBOLIC)
  endif()
endforeach()
configure_file(cmake/version.h.in ${ETSDRE_BUILD_INCLUDE}/etsdre/version.h @ONLY)

set(ETSDRE_WARNINGS -Wall -Wextra -Wno-unused-parameter)
if(ETSDRE_PCH)
  list(APPEND ETSDRE_WARNINGS -Winvalid-pch)  # a precompiled header the compiler cannot use
endif()
# ccache caches a file compiled with a precompiled header only with these sloppinesses (it cannot
# see the macros and time macros a .gch holds, and the .gch is always newer than the compile's
# start): the launcher of the targets that take a precompiled header (all with ETSDRE_PCH, the
# test programs with ETSDRE_TESTS_PCH: tests/CMakeLists.txt).
set(ETSDRE_PCH_LAUNCHER ${CMAKE_CXX_COMPILER_LAUNCHER})
if(CMAKE_CXX_COMPILER_LAUNCHER MATCHES "(^|/)ccache$")
  set(ETSDRE_PCH_LAUNCHER env
    CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
    ${CMAKE_CXX_COMPILER_LAUNCHER})
endif()
if(ETSDRE_PCH)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${ETSDRE_PCH_LAUNCHER})
endif()
include(cmake/EtsdrePch.cmake)
include(cmake/EtsdreHelpers.cmake)
include(cmake/EtsdrePlugin.cmake)

add_subdirectory(models)
add_subdirectory(synthesis)
add_subdirectory(verify)
# The paper's experiments (etsdre::paper), built always: the command line links it.
add_subdirectory(benchmarks/paper)
add_subdirectory(apps)

if(ETSDRE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
# The Python package (python/, docs/python.md): pybind11 and numpy of /usr/bin/python3 when it
# exists (a pyenv `python3` on PATH may lack numpy); -DPython3_EXECUTABLE=... picks another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter of the etsdre Python package")
endif()
find_package(Python3 3.8 QUIET COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 2.6 CONFIG QUIET)
if(Python3_FOUND AND pybind11_FOUND)
  option(ETSDRE_PYTHON "Build the Python package etsdre (python/, docs/python.md)" ON)
else()
  option(ETSDRE_PYTHON "Build the Python package etsdre (python/, docs/python.md)" OFF)
  if(ETSDRE_PYTHON)
    message(FATAL_ERROR "ETSDRE_PYTHON=ON needs pybind11 and Python 3 with its development files "
                        "and numpy (Debian: pybind11-dev python3-dev python3-numpy)")
  endif()
  message(STATUS "etsdre: ETSDRE_PYTHON off: no pybind11, or no Python 3 with development files "
                 "and numpy (Debian: pybind11-dev python3-dev python3-numpy)")
endif()
if(ETSDRE_PYTHON)
  message(STATUS "etsdre: Python package for ${Python3_EXECUTABLE} (${Python3_VERSION}, numpy "
                 "${Python3_NumPy_VERSION}, pybind11 ${pybind11_VERSION})")
  add_subdirectory(python)
endif()
if(ETSDRE_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(ETSDRE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

# ---- install / export: find_package(etsdre) for outside projects and model plugins ----
include(CMakePackageConfigHelpers)
# (A build with imported modules has no package of its own to install.)
if(NOT ETSDRE_IMPORT_MODULES)
  install(EXPORT etsdreTargets NAMESPACE etsdre:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/etsdre)
endif()
configure_package_config_file(cmake/etsdreConfig.cmake.in
  ${CMAKE_BINARY_DIR}/etsdreConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/etsdre)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/etsdreConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/etsdreConfig.cmake ${CMAKE_BINARY_DIR}/etsdreConfigVersion.cmake
  cmake/EtsdrePlugin.cmake cmake/EtsdreReferenceBlas.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/etsdre)
install(FILES ${ETSDRE_BUILD_INCLUDE}/etsdre/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/etsdre)
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/etsdre/scenarios)
install(DIRECTORY apps/plots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/etsdre/plots)
