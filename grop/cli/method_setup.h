// Shared by `grop run` and `grop methods`: the registry with the built-in methods and any
// --plugin libraries.
#pragma once

#include <string>
#include <vector>

#include "grop/method_registry.h"

namespace grop::cli {

void FillRegistry(MethodRegistry& registry, const std::vector<std::string>& plugins);

}  // namespace grop::cli
