#include "grop/plugin_loader.h"

#include <dlfcn.h>

#include <stdexcept>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/sdk/grop_plugin.h"
#include "grop/sha256.h"

namespace grop {

void LoadPlugin(MethodRegistry& registry, const std::filesystem::path& library) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(library, ec))
    throw UsageError("plugin " + library.string() + ": no such file");
  const std::string path = std::filesystem::absolute(library).lexically_normal().string();
  const std::string where = "plugin " + path + ": ";
  // RTLD_LOCAL: two plugins may each carry their own copy of grop_core without clashing.
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw std::runtime_error(where + "cannot load: " + ::dlerror());
  auto abi = reinterpret_cast<GropPluginAbiVersionFn>(::dlsym(handle, "grop_plugin_abi_version"));
  auto tc = reinterpret_cast<GropPluginToolchainFn>(::dlsym(handle, "grop_plugin_toolchain"));
  auto reg = reinterpret_cast<GropPluginRegisterFn>(::dlsym(handle, "grop_plugin_register"));
  if (!abi || !tc || !reg)
    throw std::runtime_error(where +
                             "not a GROP plugin (no grop_plugin_* entry points; use GROP_PLUGIN "
                             "from grop/sdk/grop_plugin.h)");
  if (abi() != GROP_PLUGIN_ABI_VERSION)
    throw std::runtime_error(where + "built for GROP plugin ABI " + std::to_string(abi()) +
                             ", this grop speaks ABI " + std::to_string(GROP_PLUGIN_ABI_VERSION) +
                             ": rebuild it against this GROP");
  if (std::string(tc()) != GROP_PLUGIN_TOOLCHAIN)
    throw std::runtime_error(where + "built with " + tc() + ", this grop with " +
                             GROP_PLUGIN_TOOLCHAIN + ": rebuild it with the same toolchain");
  registry.SetSource(path, Sha256Hex(ReadFile(path)));
  char err[1024] = {0};
  const int rc = reg(&registry, err, sizeof err);
  registry.SetSource("builtin", "");
  if (rc != 0) throw std::runtime_error(where + "registration failed: " + err);
  // The handle is never closed: method instances and factories point into the library.
}

}  // namespace grop
