# A user model built as an etsdre plugin, outside the etsdre source tree:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/etsdre/prefix && cmake --build build
# produces build/libmass_spring_damper.so.
cmake_minimum_required(VERSION 3.20)
project(etsdre_user_model LANGUAGES CXX)

find_package(etsdre REQUIRED)
etsdre_add_model_plugin(mass_spring_damper msd.cc)
