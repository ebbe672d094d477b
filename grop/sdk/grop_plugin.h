// GROP plugin SDK: write a method in C++, build it out of tree as a shared library, run it with
//   grop run --plugin path/libmymethod.so --method mymethod --pairs LIST --out RESULTS.csv
//
// A plugin implements grop::Method (grop/method.h: Predict gets the two crops and their
// intrinsics, returns R query-from-reference, a score and a status), declares its options in a
// grop::MethodInfo, and registers it from one function named in GROP_PLUGIN:
//
//   #include <grop/sdk/grop_plugin.h>
//   class Mine : public grop::Method { ... };
//   static void Register(grop::MethodRegistry& r) {
//     grop::MethodInfo info;
//     info.name = "mine";
//     info.options = {grop::OptionSpec::Double("angle_deg", 0.0, "guess, degrees")};
//     r.Register(info, [](const grop::Options& o) { return std::make_unique<Mine>(o); });
//   }
//   GROP_PLUGIN(Register)
//
// CMake (examples/plugin/CMakeLists.txt is a complete project):
//   find_package(grop 0.1 REQUIRED)          # CMAKE_PREFIX_PATH = GROP's install prefix
//   add_library(mymethod MODULE mine.cc)
//   target_link_libraries(mymethod PRIVATE grop::grop_core)
//
// Compatibility: the interface is C++ (std::string, cv::Mat, Eigen), so a plugin must be built
// with the same compiler family and standard library as the grop program and against the same
// GROP_PLUGIN_ABI_VERSION. grop checks both when it loads the library and refuses a mismatch with
// a message saying what to rebuild. The ABI version goes up whenever method.h or
// method_registry.h change in a way that breaks compiled plugins.
#pragma once

#include <cstddef>
#include <cstdio>
#include <exception>

#include "grop/method.h"
#include "grop/method_registry.h"

// 2 since December 21: MethodInfo gained input_files and OptionSpec affects_results, which
// change both structs' layouts (a plugin built against version 1 would register garbage).
// 3 since December 25: ViewInput gained `depth` and `mask`, MethodInfo `wants_depth`,
// `wants_masks` and `depth_option` (docs/depth.md): a plugin that sets wants_depth gets each
// view's depth crop in metres with the crop's intrinsics.
#define GROP_PLUGIN_ABI_VERSION 3

// The toolchain facts that must match between grop and a plugin.
#if defined(__GLIBCXX__)
#define GROP_PLUGIN_STDLIB_STR_(x) #x
#define GROP_PLUGIN_STDLIB_STR(x) GROP_PLUGIN_STDLIB_STR_(x)
#define GROP_PLUGIN_TOOLCHAIN                                                                \
  "libstdc++ " GROP_PLUGIN_STDLIB_STR(_GLIBCXX_RELEASE) " cxx11abi " GROP_PLUGIN_STDLIB_STR( \
      _GLIBCXX_USE_CXX11_ABI)
#elif defined(_LIBCPP_VERSION)
#define GROP_PLUGIN_TOOLCHAIN "libc++"
#else
#define GROP_PLUGIN_TOOLCHAIN "unknown"
#endif

extern "C" {
// The three entry points GROP_PLUGIN defines; grop looks them up with dlsym.
using GropPluginAbiVersionFn = int (*)();
using GropPluginToolchainFn = const char* (*)();
// Returns 0 on success; otherwise writes a message (NUL-terminated, at most error_size bytes).
using GropPluginRegisterFn = int (*)(grop::MethodRegistry* registry, char* error,
                                     std::size_t error_size);
}

// Defines the plugin's entry points around `register_fn`, a void(grop::MethodRegistry&).
#define GROP_PLUGIN(register_fn)                                                          \
  extern "C" __attribute__((visibility("default"))) int grop_plugin_abi_version() {       \
    return GROP_PLUGIN_ABI_VERSION;                                                       \
  }                                                                                       \
  extern "C" __attribute__((visibility("default"))) const char* grop_plugin_toolchain() { \
    return GROP_PLUGIN_TOOLCHAIN;                                                         \
  }                                                                                       \
  extern "C" __attribute__((visibility("default"))) int grop_plugin_register(             \
      grop::MethodRegistry* registry, char* error, std::size_t error_size) {              \
    try {                                                                                 \
      register_fn(*registry);                                                             \
      return 0;                                                                           \
    } catch (const std::exception& e) {                                                   \
      std::snprintf(error, error_size, "%s", e.what());                                   \
    } catch (...) {                                                                       \
      std::snprintf(error, error_size, "unknown exception");                              \
    }                                                                                     \
    return 1;                                                                             \
  }
