# A tiny outside project using an installed etsdre (tests/scripts/install_consumer.sh and
# tests/scripts/plugin.sh build it against a temporary prefix).
cmake_minimum_required(VERSION 3.20)
project(etsdre_consumer LANGUAGES CXX)

find_package(etsdre REQUIRED)

add_executable(etsdre_consumer consumer.cc)
target_link_libraries(etsdre_consumer PRIVATE etsdre::models etsdre::synthesis)

# A deliberately broken plugin: its entry point reports a wrong ABI version.
etsdre_add_model_plugin(bad_abi_plugin bad_abi_plugin.cc)

# An autonomous user model (no inputs) for `etsdre roa` on a plugin.
etsdre_add_model_plugin(autonomous_plugin autonomous_plugin.cc)
