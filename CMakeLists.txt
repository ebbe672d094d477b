cmake_minimum_required(VERSION 3.25)
project(grop VERSION 0.1.0 LANGUAGES CXX)

# GROP: benchmark and evaluation harness for generalizable relative object pose estimation.
# Module targets (dependencies point one way, core at the bottom, the command line at the top):
#   grop_core       grop/          geometry, crops, randomness, file formats, evaluation
#   grop_renderers  renderers/     renderer interface, OSMesa backend, Assimp mesh I/O, procedural objects
#   grop_cli        app/cli/       the `grop` program and its subcommands (app/: the composition,
#                                  the one folder that includes every other; grop/ includes none)
#   grop_reports    reports/       leaderboards, paper tables, paired tests, curves, HTML report
#   grop_baselines  baselines/     feature-matching baselines (sparse, dense) and two-view geometry
#   grop_nets       nets/          pretrained networks shared by several methods (XFeat, LighterGlue)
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
# Sanitizers for the whole build, e.g. -DGROP_SANITIZE=address,undefined (scripts/test_asan.sh).
set(GROP_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list for every target (empty: none)")
# libFuzzer targets (tests/fuzz/, scripts/fuzz.sh): clang only; instruments every target for
# coverage and, unless GROP_SANITIZE says otherwise, with ASan + UBSan.
option(GROP_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
# Unity build (CMake's UNITY_BUILD): each target's sources compile in batches of up to 16 files,
# so that the heavy headers they all include (LibTorch's torch/torch.h alone is some 20 s of
# parsing a file, then OpenCV, Eigen, nlohmann-json, CLI11, GoogleTest) are parsed once a batch
# instead of once a file: it halves a clean build's compiler time (README, "Build and test
# times"). The price: names in anonymous namespaces must be unique within a target, and editing
# one file recompiles its batch; -DGROP_UNITY_BUILD=OFF compiles file by file for development.
option(GROP_UNITY_BUILD "Compile each target's sources in batches (faster clean builds)" ON)
if(GROP_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 16)
endif()

add_compile_options(-Wall -Wextra)
if(GROP_WERROR)
  add_compile_options(-Werror)
endif()
if(GROP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GROP_FUZZ needs clang (libFuzzer): CXX=clang++ cmake ...")
  endif()
  if(GROP_SANITIZE STREQUAL "")
    set(GROP_SANITIZE address,undefined)
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(NOT GROP_SANITIZE STREQUAL "")
  # No recovery: the first report of undefined behaviour aborts, so tests and fuzzers fail on it.
  add_compile_options(-fsanitize=${GROP_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${GROP_SANITIZE})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12's -Wmaybe-uninitialized misfires in libstdc++'s <regex> and <functional> under
    # -fsanitize=address (std::function inside std::regex's states); clang has no such warning.
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(Threads REQUIRED)
# LibTorch (Debian libtorch-dev) for the learned methods (ours, relpose, regress), the pretrained
# networks (xfeat-lg, xfeat-dense) and `grop train`; found here so its imported targets are visible
# to every directory. OFF builds everything else, `grop` included, without them (for a machine
# without LibTorch); the cases of the command-line tests that need them skip
# (GROP_SKIP_WITHOUT_TORCH, tests/test_util.h).
option(GROP_WITH_TORCH "Build the LibTorch methods and grop train" ON)
if(GROP_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()
# OFF keeps the LibTorch methods and `grop train` out of the `grop` program and the method
# registry (grop_builtin_methods), and builds no LibTorch module (grop/torch_module.h), while
# their libraries and test programs are still built; their command-line cases then skip. (The
# sanitizer stage used it before `grop` opened LibTorch on demand: linked with it, every start
# under ASan took seconds.) GROP_TORCH_METHODS is the effective setting, also a compile
# definition (0 or 1) of the registry and the test utilities (builtin_methods.cc, app.cc,
# tests/test_util.h).
option(GROP_CLI_WITH_TORCH "Register the LibTorch methods and grop train in grop" ON)
if(GROP_WITH_TORCH AND GROP_CLI_WITH_TORCH)
  set(GROP_TORCH_METHODS ON)
else()
  set(GROP_TORCH_METHODS OFF)
endif()
# The LibTorch module (grop/CMakeLists.txt) links GROP's static libraries into a shared object, so
# with it everything compiles as position-independent code. -fno-semantic-interposition keeps
# the code as fast as the executable's default (PIE): without it GCC may not inline or call
# directly a global function another library could replace, which nothing here does.
# The Python module (python/, docs/python.md) is a shared object too. Off by default under the
# sanitizers (scripts/test_asan.sh, fuzz.sh): an instrumented module cannot be loaded into an
# uninstrumented python3 (the sanitizer runtime must come first in the process).
if(GROP_SANITIZE STREQUAL "")
  set(grop_python_default ON)
else()
  set(grop_python_default OFF)
endif()
option(GROP_PYTHON "Build the Python module (import grop; pybind11, Debian's python3)"
       ${grop_python_default})
if(GROP_TORCH_METHODS OR GROP_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-fno-semantic-interposition)
  endif()
endif()
# clang before 16 does not compile LibTorch's headers as C++20: it instantiates std::vector's
# constexpr members for c10::IValue while that type is still incomplete. The targets whose
# sources include them compile as C++17 there (grop_torch_cxx), which their code allows: clang
# takes the C++20 forms they meet in GROP's headers (defaulted comparisons) as extensions.
# libstdc++ keeps one ABI across the two standards, so they link with the C++20 rest. GCC, the
# default build, compiles every target as C++20.
#
# They also share one precompiled <torch/torch.h>: parsing it costs about 20 s a translation unit
# (GCC -O3; 16 s under clang with the sanitizers), and some twenty of them include it, so from
# scratch the builds spent minutes reading the same header. grop_torch_pch compiles it once
# (cmake/torch_pch.cc is empty) with the flags every user of it has: LibTorch's, the global
# warnings, and the standard set here; GCC's -Winvalid-pch (which CMake adds) with -Werror makes
# a header that could not be used an error instead of a silent slow build.
function(grop_torch_cxx_flags t)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 16)
    set_target_properties(${t} PROPERTIES CXX_STANDARD 17)
    target_compile_options(${t} PRIVATE -Wno-c++20-extensions)
  endif()
endfunction()
if(GROP_WITH_TORCH)
  add_library(grop_torch_pch OBJECT cmake/torch_pch.cc)
  target_link_libraries(grop_torch_pch PRIVATE ${TORCH_LIBRARIES})
  target_compile_options(grop_torch_pch PRIVATE -Wno-unused-parameter)
  target_precompile_headers(grop_torch_pch PRIVATE <torch/torch.h>)
  grop_torch_cxx_flags(grop_torch_pch)
endif()
function(grop_torch_cxx)
  foreach(t IN LISTS ARGN)
    grop_torch_cxx_flags(${t})
    target_precompile_headers(${t} REUSE_FROM grop_torch_pch)
    # With CMAKE_POSITION_INDEPENDENT_CODE (above) the header is compiled -fPIC; GCC refuses it
    # to code compiled -fPIE (what programs get), so the programs that use it compile -fPIC too
    # (they still link as PIE executables; the code differs only in how it may be relocated).
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "EXECUTABLE" AND CMAKE_POSITION_INDEPENDENT_CODE)
      set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE OFF)
      target_compile_options(${t} PRIVATE -fPIC)
    endif()
  endforeach()
endfunction()

# The git revision is baked in at build time (not configure time) so `grop --version` never lies.
add_custom_target(grop_version_stamp
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/grop/version_info.h
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/version_stamp.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/grop/version_info.h
  COMMENT "Stamping git revision")

include(GNUInstallDirs)
# Where the LibTorch module is installed, and its path relative to `grop` (grop/torch_module.cc
# finds it by that path in the build tree and in an install alike; app/CMakeLists.txt builds it).
set(GROP_TORCH_MODULE_DIR ${CMAKE_INSTALL_LIBDIR}/grop)
file(RELATIVE_PATH GROP_TORCH_MODULE_RELATIVE_PATH ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_LIBDIR}/grop/grop_torch_methods.so)
add_subdirectory(grop)
add_subdirectory(pairs)
add_subdirectory(methods)
if(GROP_WITH_TORCH)
  add_subdirectory(nets)
endif()
add_subdirectory(reports)
add_subdirectory(baselines)

add_subdirectory(renderers)
# The program's composition last: it includes every layer above.
add_subdirectory(app)
# The Python module: the core and the built-in methods' registry, as the program has them.
if(GROP_PYTHON)
  add_subdirectory(python)
endif()

# The installed CMake package, so that plugins build out of tree (examples/plugin/):
# find_package(grop) -> grop::grop_core, headers under include/grop/. Also exported from the build
# tree (CMAKE_PREFIX_PATH=<build dir> works without installing).
include(CMakePackageConfigHelpers)
install(TARGETS grop_core EXPORT gropTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS grop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY grop/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/grop
        FILES_MATCHING PATTERN "*.h")
set(GROP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/grop)
install(EXPORT gropTargets NAMESPACE grop:: DESTINATION ${GROP_CMAKE_DIR})
configure_package_config_file(cmake/gropConfig.cmake.in ${CMAKE_BINARY_DIR}/gropConfig.cmake
                              INSTALL_DESTINATION ${GROP_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/gropConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/gropConfig.cmake ${CMAKE_BINARY_DIR}/gropConfigVersion.cmake
        DESTINATION ${GROP_CMAKE_DIR})
export(EXPORT gropTargets NAMESPACE grop:: FILE ${CMAKE_BINARY_DIR}/gropTargets.cmake)

if(GROP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(GROP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
