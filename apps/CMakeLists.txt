# The `etsdre` command line: thin, parses, calls the libraries, writes files and plots.
# Everything but the subcommands (cmd_*.cc) and main.cc — what the subcommands write and share:
# summaries, output files, plots, the scenario checks — is the static library
# etsdre_cli_outputs, linked by the executable and the Python package (python/), so both build
# the same summaries from the same code. Not installed.
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
set(cli_output_srcs ${app_srcs})
list(FILTER cli_output_srcs EXCLUDE REGEX "/(cmd_[^/]*|main)\\.cc$")
list(REMOVE_ITEM app_srcs ${cli_output_srcs})
add_library(etsdre_cli_outputs STATIC ${cli_output_srcs})
target_compile_options(etsdre_cli_outputs PRIVATE ${ETSDRE_WARNINGS})
target_include_directories(etsdre_cli_outputs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(etsdre_cli_outputs PUBLIC etsdre::paper etsdre::verify etsdre::synthesis
  etsdre::models CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp Threads::Threads)
add_executable(etsdre ${app_srcs})
target_compile_options(etsdre PRIVATE ${ETSDRE_WARNINGS})
target_link_libraries(etsdre PRIVATE etsdre_cli_outputs)
# One precompiled header each (a static library's -fPIC and an executable's -fPIE differ).
foreach(t etsdre_cli_outputs etsdre)
  etsdre_precompile(${t} <CLI/CLI.hpp> <nlohmann/json.hpp> <yaml-cpp/yaml.h>)
endforeach()
install(TARGETS etsdre RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
