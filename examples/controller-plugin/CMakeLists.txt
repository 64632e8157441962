# An out-of-tree tracklab controller plugin, built against an installed tracklab:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<tracklab prefix> && cmake --build build
#   TRACKLAB_PLUGIN_PATH=$PWD/build tracklab run --controller kanayama ...
# or `cmake --install build` to put it beside the built-ins.
cmake_minimum_required(VERSION 3.25)
project(tracklab_kanayama LANGUAGES C)

find_package(tracklab REQUIRED)

# The host finds libtracklab_<name>.so by name; a MODULE library is one dlopen() can load.
add_library(tracklab_kanayama MODULE kanayama.c)
target_link_libraries(tracklab_kanayama PRIVATE tracklab::abi m)
set_target_properties(tracklab_kanayama PROPERTIES PREFIX "lib" OUTPUT_NAME tracklab_kanayama
  C_STANDARD 11 C_VISIBILITY_PRESET hidden)
install(TARGETS tracklab_kanayama LIBRARY DESTINATION ${tracklab_PLUGIN_INSTALL_DIR})
