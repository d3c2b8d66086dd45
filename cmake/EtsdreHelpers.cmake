# etsdre_add_module(NAME <name> DIR <folder> DEPS <public deps...> PRIVATE_DEPS <...>)
# One library per folder (models/, synthesis/riccati/, verify/roa/, ...): every .cc in the
# folder (recursively) is compiled in, every .h is installed under include/etsdre/<folder>/,
# except those under an internal/ subfolder, which stay in the build tree (tests and
# benchmarks reach them; users do not).
function(etsdre_add_module)
  cmake_parse_arguments(M "" "NAME;DIR" "DEPS;PRIVATE_DEPS" ${ARGN})
  if(M_NAME IN_LIST ETSDRE_IMPORT_MODULES)
    # Not compiled here: the shared library of the same module in ETSDRE_IMPORT_FROM, a build of
    # the same source (CI's sanitizer stage takes the modules it does not instrument from the
    # Release build).
    file(RELATIVE_PATH rel ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR})
    set(lib ${ETSDRE_IMPORT_FROM}/${rel}/libetsdre_${M_NAME}.so)
    if(NOT EXISTS ${lib})
      message(FATAL_ERROR "ETSDRE_IMPORT_MODULES: ${lib} does not exist (build ${M_NAME} in "
                          "ETSDRE_IMPORT_FROM=${ETSDRE_IMPORT_FROM} first)")
    endif()
    add_library(etsdre_${M_NAME} SHARED IMPORTED GLOBAL)
    set_target_properties(etsdre_${M_NAME} PROPERTIES IMPORTED_LOCATION ${lib}
      INTERFACE_INCLUDE_DIRECTORIES ${ETSDRE_BUILD_INCLUDE})
    target_link_libraries(etsdre_${M_NAME} INTERFACE ${M_DEPS})
    add_library(etsdre::${M_NAME} ALIAS etsdre_${M_NAME})
    return()
  endif()
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${M_DIR}/*.cc)
  file(GLOB_RECURSE hdrs CONFIGURE_DEPENDS RELATIVE ${CMAKE_SOURCE_DIR}/${M_DIR} ${CMAKE_SOURCE_DIR}/${M_DIR}/*.h)
  if(NOT srcs)
    # A module whose sources have not landed yet is a header-only interface library.
    add_library(etsdre_${M_NAME} INTERFACE)
    add_library(etsdre::${M_NAME} ALIAS etsdre_${M_NAME})
    target_include_directories(etsdre_${M_NAME} INTERFACE
      $<BUILD_INTERFACE:${ETSDRE_BUILD_INCLUDE}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(etsdre_${M_NAME} INTERFACE ${M_DEPS})
    install(TARGETS etsdre_${M_NAME} EXPORT etsdreTargets)
    return()
  endif()
  add_library(etsdre_${M_NAME} ${srcs})
  add_library(etsdre::${M_NAME} ALIAS etsdre_${M_NAME})
  set_target_properties(etsdre_${M_NAME} PROPERTIES EXPORT_NAME ${M_NAME})
  target_include_directories(etsdre_${M_NAME} PUBLIC
    $<BUILD_INTERFACE:${ETSDRE_BUILD_INCLUDE}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(etsdre_${M_NAME} PRIVATE ${ETSDRE_WARNINGS})
  if(ETSDRE_SANITIZE AND M_NAME IN_LIST ETSDRE_SANITIZE_EXCEPT)
    # After the global -fsanitize=...
    target_compile_options(etsdre_${M_NAME} PRIVATE -fno-sanitize=all)
  elseif(ETSDRE_BUILD_FUZZERS AND M_NAME IN_LIST ETSDRE_FUZZ_COVERAGE)
    target_compile_options(etsdre_${M_NAME} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
  target_compile_features(etsdre_${M_NAME} PUBLIC cxx_std_20)
  target_link_libraries(etsdre_${M_NAME} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  if((ETSDRE_SANITIZE AND M_NAME IN_LIST ETSDRE_SANITIZE_EXCEPT) OR
     (ETSDRE_BUILD_FUZZERS AND M_NAME IN_LIST ETSDRE_FUZZ_COVERAGE))
    # Its own precompiled header: clang refuses one built with other -fsanitize flags.
    etsdre_precompile(etsdre_${M_NAME})
  else()
    etsdre_precompile_module(etsdre_${M_NAME})
  endif()
  install(TARGETS etsdre_${M_NAME} EXPORT etsdreTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  list(FILTER hdrs EXCLUDE REGEX "(^|/)internal/")
  foreach(h ${hdrs})
    get_filename_component(d ${h} DIRECTORY)
    install(FILES ${CMAKE_SOURCE_DIR}/${M_DIR}/${h} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/etsdre/${M_DIR}/${d})
  endforeach()
endfunction()
