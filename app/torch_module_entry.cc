// The LibTorch module's entry point (torch_module.h): the only symbol it exports.
#include <string>

#include "app/cli/commands.h"
#include "app/torch_methods.h"
#include "grop/torch_module.h"
#include "grop/version.h"

namespace {

const char* ModuleVersionLine() {
  static const std::string line = grop::VersionLine();
  return line.c_str();
}

void AddTrain(CLI::App& app, grop::cli::Command& command) {
  command = grop::cli::AddTrainCommand(app);
}

}  // namespace

extern "C" __attribute__((visibility("default"))) const grop::TorchModuleApi* grop_torch_module() {
  static const grop::TorchModuleApi api{grop::kTorchModuleApiVersion, &ModuleVersionLine,
                                        &grop::TorchMethods, &AddTrain};
  return &api;
}
