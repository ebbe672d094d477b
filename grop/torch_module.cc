#include "grop/torch_module.h"

#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include "grop/sanitizer.h"
#include "grop/version.h"

// The module's path relative to the directory of `grop`, from grop/CMakeLists.txt.
#ifndef GROP_TORCH_MODULE_RELATIVE_PATH
#define GROP_TORCH_MODULE_RELATIVE_PATH "../lib/grop/grop_torch_methods.so"
#endif

// Under AddressSanitizer: LeakSanitizer's end-of-process check crashes ("Tracer caught signal
// 11") in a process that opened LibTorch with dlopen and ran a model (reproducible with clang 14
// and Debian's LibTorch 1.13: `grop run --method regress`, one thread; the same run with LibTorch
// preloaded, or a program linked with it, is checked cleanly). So a process that loaded the
// module skips that one check: ASan's and UBSan's checks stay on, and the LibTorch test programs,
// linked with it, still check for leaks. LeakSanitizer asks this weak hook at exit.
#ifdef GROP_ASAN
namespace {
std::atomic<bool> torch_module_loaded{false};
}
extern "C" int __lsan_is_turned_off() {
  return torch_module_loaded.load() ? 1 : 0;
}
#endif

namespace grop {

const std::vector<std::string>& TorchMethodNames() {
  static const std::vector<std::string> names = {"xfeat-lg", "xfeat-dense", "zsp",
                                                 "ours",     "relpose",     "regress"};
  return names;
}

std::filesystem::path TorchModulePath() {
  if (const char* env = std::getenv("GROP_TORCH_MODULE"); env && *env) return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path dir = ec ? std::filesystem::current_path() : exe.parent_path();
  return (dir / GROP_TORCH_MODULE_RELATIVE_PATH).lexically_normal();
}

const TorchModuleApi& LoadTorchModule() {
  static std::mutex mu;
  static const TorchModuleApi* api = nullptr;
  std::lock_guard<std::mutex> lock(mu);
  if (api) return *api;
  const std::string path = TorchModulePath().string();
  const std::string where = "the LibTorch methods' module " + path + ": ";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(where +
                             "no such file (build the target grop_torch_methods, or set "
                             "GROP_TORCH_MODULE to its path)");
  // RTLD_LOCAL: the module carries its own copy of GROP's libraries (hidden), as plugins do.
  // Never closed: the methods' factories and instances point into it.
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw std::runtime_error(where + "cannot load: " + ::dlerror());
  using Entry = const TorchModuleApi* (*)();
  const auto entry = reinterpret_cast<Entry>(::dlsym(handle, kTorchModuleEntryPoint));
  if (!entry) throw std::runtime_error(where + "no entry point " + kTorchModuleEntryPoint);
  const TorchModuleApi* a = entry();
  if (!a || a->api_version != kTorchModuleApiVersion)
    throw std::runtime_error(where + "interface version " +
                             (a ? std::to_string(a->api_version) : std::string("?")) +
                             ", this grop speaks " + std::to_string(kTorchModuleApiVersion));
  if (const std::string theirs = a->version_line(); theirs != VersionLine())
    throw std::runtime_error(where + "from another build (" + theirs + "; this program is " +
                             VersionLine() + "): rebuild, or reinstall both");
  api = a;
#ifdef GROP_ASAN
  torch_module_loaded = true;
#endif
  return *api;
}

void RegisterDeferredTorchMethods(MethodRegistry& registry) {
  registry.RegisterDeferred(TorchMethodNames(), [] { return LoadTorchModule().methods(); });
}

}  // namespace grop
