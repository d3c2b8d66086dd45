# Precompiled headers (ETSDRE_PCH): the third-party headers every translation unit of a target
# includes (Eigen, the standard library, and per target yaml-cpp, CLI11, nlohmann/json,
# GoogleTest) are parsed once per target instead of once per file. The code compiled is the same;
# only the parse is shared. A source that configures a library with a macro before including it
# (e.g. #define EIGEN_RUNTIME_NO_MALLOC) cannot take the precompiled header, which is included
# first: etsdre_configures_headers() finds such files.
set(ETSDRE_PCH_HEADERS <algorithm> <cmath> <cstdio> <functional> <map> <memory> <optional>
  <sstream> <stdexcept> <string> <utility> <vector> <Eigen/Core> <Eigen/Dense>)

# The library modules (etsdre_add_module) share one precompiled header, built by etsdre_pch with
# the flags they have in common (-fPIC, the global options); the macros a module adds (its
# *_EXPORTS, glog's) do not occur in these headers, so the header stays valid for all of them.
if(ETSDRE_PCH)
  add_library(etsdre_pch OBJECT ${CMAKE_CURRENT_LIST_DIR}/pch.cc)
  target_link_libraries(etsdre_pch PRIVATE Eigen3::Eigen yaml-cpp)
  target_compile_options(etsdre_pch PRIVATE ${ETSDRE_WARNINGS})
  target_precompile_headers(etsdre_pch PRIVATE ${ETSDRE_PCH_HEADERS} <yaml-cpp/yaml.h>)
endif()

# etsdre_precompile_module(<target>): a library module takes the shared precompiled header.
function(etsdre_precompile_module target)
  if(ETSDRE_PCH)
    target_precompile_headers(${target} REUSE_FROM etsdre_pch)
  endif()
endfunction()

# etsdre_precompile(<target> [extra headers...]): the target's own precompiled header.
function(etsdre_precompile target)
  if(ETSDRE_PCH)
    target_precompile_headers(${target} PRIVATE ${ETSDRE_PCH_HEADERS} ${ARGN})
  endif()
endfunction()

# etsdre_configures_headers(<out-var> <source>): TRUE when the source defines a macro before its
# first #include (it must not get a precompiled header).
function(etsdre_configures_headers out src)
  file(STRINGS ${src} lines REGEX "^#(include|define)" LIMIT_COUNT 1)
  if(lines MATCHES "^#define")
    set(${out} TRUE PARENT_SCOPE)
  else()
    set(${out} FALSE PARENT_SCOPE)
  endif()
endfunction()
