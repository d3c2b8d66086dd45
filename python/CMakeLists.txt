# The Python package `etsdre` (docs/python.md): etsdre/*.py and the compiled etsdre._etsdre.
# Build tree: PYTHONPATH=<build>/python. Installed: <prefix>/${ETSDRE_PYTHON_INSTALL_DIR}.
set(ETSDRE_PYTHON_INSTALL_DIR
  "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
  CACHE STRING "Where cmake --install puts the etsdre package, relative to the prefix")
set(package_dir ${CMAKE_BINARY_DIR}/python/etsdre)

pybind11_add_module(_etsdre MODULE NO_EXTRAS src/etsdre_module.cc)
target_compile_options(_etsdre PRIVATE ${ETSDRE_WARNINGS})
target_link_libraries(_etsdre PRIVATE etsdre_cli_outputs)
# The installed module finds the installed libraries: $ORIGIN/<site-packages/etsdre to lib>.
file(RELATIVE_PATH to_libdir "/prefix/${ETSDRE_PYTHON_INSTALL_DIR}/etsdre"
  "/prefix/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(_etsdre PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir}
  INSTALL_RPATH "$ORIGIN/${to_libdir}")

# The pure-Python files, copied next to the module (configure_file re-copies on change).
file(GLOB package_py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/etsdre/*.py)
foreach(f ${package_py})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${package_dir}/${name} COPYONLY)
endforeach()

install(TARGETS _etsdre LIBRARY DESTINATION ${ETSDRE_PYTHON_INSTALL_DIR}/etsdre)
install(FILES ${package_py} DESTINATION ${ETSDRE_PYTHON_INSTALL_DIR}/etsdre)

if(ETSDRE_BUILD_TESTS)
  # pytest, scipy and numpy of the same interpreter (Debian: python3-pytest, python3-scipy).
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, scipy, numpy"
    RESULT_VARIABLE have_pytest OUTPUT_QUIET ERROR_QUIET)
  if(have_pytest EQUAL 0)
    add_test(NAME python.pytest COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
      ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python.pytest PROPERTIES TIMEOUT 300 ENVIRONMENT
      "PYTHONPATH=${CMAKE_BINARY_DIR}/python;ETSDRE_CLI=$<TARGET_FILE:etsdre>;ETSDRE_SOURCE=${CMAKE_SOURCE_DIR};MPLBACKEND=Agg")
  else()
    message(STATUS "etsdre: the Python tests are not registered: ${Python3_EXECUTABLE} lacks "
                   "pytest, scipy or numpy (Debian: python3-pytest python3-scipy)")
  endif()
endif()
