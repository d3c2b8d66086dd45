# The `etsdre` command line: thin, parses, calls the libraries, writes files and plots.
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(etsdre ${app_srcs})
target_compile_options(etsdre PRIVATE ${ETSDRE_WARNINGS})
target_link_libraries(etsdre PRIVATE etsdre::paper etsdre::verify etsdre::synthesis etsdre::models CLI11::CLI11
  nlohmann_json::nlohmann_json yaml-cpp Threads::Threads)
install(TARGETS etsdre RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
