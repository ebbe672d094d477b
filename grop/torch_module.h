// The LibTorch module: grop's methods that run on LibTorch (torch_methods.h) and `grop train`,
// built as a library of their own (grop_torch_methods.so) that `grop` opens only when one of them
// is asked for.
//
// Why: loading LibTorch costs about a second of CPU at every start (its libraries register
// thousands of operators, and the dynamic linker resolves their symbols across some 300
// libraries; measured on this project's 2-core machine: an empty program linked with
// libtorch_cpu takes 0.95 s, `grop --version` linked with it 0.76 s against 0.30 s without). Most
// commands (make-pairs, eval, report, merge, a run of a classical method) never use it.
//
// Where: `GROP_TORCH_MODULE` if set, else kTorchModuleRelativePath from the directory of the
// running program (/proc/self/exe): the build tree and an install lay the two out alike
// (bin/grop, lib/grop/grop_torch_methods.so; grop/CMakeLists.txt). The module must come from the
// same build as the program: its version line (git revision, build type) must match.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "grop/method_registry.h"

namespace CLI {
class App;
}

namespace grop {

namespace cli {
struct Command;
}

// The module's entry point, `grop_torch_module`, returns this table.
struct TorchModuleApi {
  int api_version;                // kTorchModuleApiVersion of the module's build
  const char* (*version_line)();  // VersionLine() of the module's build
  std::vector<std::pair<MethodInfo, MethodFactory>> (*methods)();   // TorchMethods()
  void (*add_train_command)(CLI::App& app, cli::Command& command);  // cli::AddTrainCommand
};
inline constexpr int kTorchModuleApiVersion = 1;
inline constexpr const char* kTorchModuleEntryPoint = "grop_torch_module";

// The LibTorch methods' names, known without loading the module; the module provides exactly
// these (MethodRegistry::RegisterDeferred checks).
const std::vector<std::string>& TorchMethodNames();

// Where this program looks for the module (see above).
std::filesystem::path TorchModulePath();

// Loads the module once (later calls return the same table). Throws std::runtime_error naming
// the path and the reason (missing, not loadable, another build's).
const TorchModuleApi& LoadTorchModule();

// Registers TorchMethodNames() as deferred methods whose first lookup loads the module.
void RegisterDeferredTorchMethods(MethodRegistry& registry);

}  // namespace grop
