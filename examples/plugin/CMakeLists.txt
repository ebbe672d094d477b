# An out-of-tree GROP method plugin: builds against an installed GROP (find_package(grop)).
#
#   cmake -S examples/plugin -B /tmp/plugin-build -DCMAKE_PREFIX_PATH=<GROP install prefix>
#   cmake --build /tmp/plugin-build
#   grop run --plugin /tmp/plugin-build/libgrop_example_plugin.so --method example_zrot ...
cmake_minimum_required(VERSION 3.25)
project(grop_example_plugin LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(grop 0.1 REQUIRED)

# MODULE: a library to dlopen, not to link against.
add_library(grop_example_plugin MODULE example_plugin.cc)
target_link_libraries(grop_example_plugin PRIVATE grop::grop_core)
target_compile_options(grop_example_plugin PRIVATE -Wall -Wextra)
# Only the GROP_PLUGIN entry points are exported; the copy of grop_core inside stays private.
set_target_properties(grop_example_plugin PROPERTIES CXX_VISIBILITY_PRESET hidden)
target_link_options(grop_example_plugin PRIVATE -Wl,--exclude-libs,ALL)
