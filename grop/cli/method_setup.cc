#include "grop/cli/method_setup.h"

#include "grop/builtin_methods.h"
#include "grop/plugin_loader.h"

namespace grop::cli {

void FillRegistry(MethodRegistry& registry, const std::vector<std::string>& plugins) {
  RegisterBuiltinMethods(registry);
  for (const auto& p : plugins) LoadPlugin(registry, p);
}

}  // namespace grop::cli
