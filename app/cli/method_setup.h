// Shared by `grop run`, `grop sweep` and `grop methods`: the registry with the built-in methods
// and any --plugin libraries, and the run's thread budget handed to the method.
#pragma once

#include <string>
#include <vector>

#include "grop/method_registry.h"
#include "reports/inputs.h"

namespace grop::cli {

void FillRegistry(MethodRegistry& registry, const std::vector<std::string>& plugins);

// An internally parallel method (MethodInfo: one instance, its own threads; the LibTorch methods)
// whose integer option `threads` is 0 ("every core") gets `run_threads` there when the run was
// given a budget (`grop run --threads N`, a sweep's "threads"; run_threads > 0), so that the
// budget bounds the cores whatever the method. Other methods and set values are left as they are.
// `threads` changes no result (OptionSpec::affects_results), so resuming with another is allowed.
Options WithRunThreads(const MethodRegistry& registry, const std::string& method, Options options,
                       int run_threads);

// An option's declared default by method and option name (reports::OptionDefaultFn, for results
// whose provenance predates the option): nullopt for a method or option the registry does not
// know, or a method whose module cannot be loaded. The registry must outlive the function.
reports::OptionDefaultFn OptionDefaults(const MethodRegistry& registry);

}  // namespace grop::cli
