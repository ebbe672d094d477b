cmake_minimum_required(VERSION 3.25)
project(grop VERSION 0.1.0 LANGUAGES CXX)

# GROP: benchmark and evaluation harness for generalizable relative object pose estimation.
# Module targets (dependencies point one way, core at the bottom, the command line at the top):
#   grop_core       grop/          geometry, crops, randomness, file formats, evaluation
#   grop_renderers  renderers/     renderer interface, OSMesa backend, Assimp mesh I/O, procedural objects
#   grop_cli        grop/cli/      the `grop` program and its subcommands
# Later modules (renderers/, pairs/, baselines/, methods/, reports/) add their own targets.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GROP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GROP_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(GROP_WERROR "Treat warnings as errors" OFF)

add_compile_options(-Wall -Wextra)
if(GROP_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(Threads REQUIRED)

# The git revision is baked in at build time (not configure time) so `grop --version` never lies.
add_custom_target(grop_version_stamp
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/grop/version_info.h
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/version_stamp.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/grop/version_info.h
  COMMENT "Stamping git revision")

add_subdirectory(grop)
add_subdirectory(renderers)

if(GROP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
