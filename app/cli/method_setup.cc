#include "app/cli/method_setup.h"

#include "app/builtin_methods.h"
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

reports::OptionDefaultFn OptionDefaults(const MethodRegistry& registry) {
  return [&registry](const std::string& method, const std::string& option) -> std::optional<Json> {
    if (!registry.Has(method)) return std::nullopt;
    try {
      for (const OptionSpec& spec : registry.Info(method).options)
        if (spec.name == option) return spec.default_value;
    } catch (const std::exception&) {
      // The LibTorch module missing or from another build: the label shows "(unset)".
    }
    return std::nullopt;
  };
}

}  // namespace grop::cli
