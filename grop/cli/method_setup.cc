#include "grop/cli/method_setup.h"

#include "grop/builtin_methods.h"
#include "grop/plugin_loader.h"

namespace grop::cli {

void FillRegistry(MethodRegistry& registry, const std::vector<std::string>& plugins) {
  RegisterBuiltinMethods(registry);
  for (const auto& p : plugins) LoadPlugin(registry, p);
}

Options WithRunThreads(const MethodRegistry& registry, const std::string& method, Options options,
                       int run_threads) {
  const MethodInfo& info = registry.Info(method);
  if (run_threads <= 0 || !info.internally_parallel) return options;
  for (const OptionSpec& spec : info.options) {
    if (spec.name == "threads" && spec.type == OptionSpec::Type::kInt &&
        options.Int("threads") == 0 && run_threads <= spec.max)
      options.Set("threads", run_threads);
  }
  return options;
}

}  // namespace grop::cli
