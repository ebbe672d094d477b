// Loading shared-library plugins (grop/sdk/grop_plugin.h) into a registry.
#pragma once

#include <filesystem>

#include "grop/method_registry.h"

namespace grop {

// dlopens `library`, checks its ABI version and toolchain against this program's, and calls its
// registration function; the methods it registers carry the library's path and SHA-256 as their
// source (written into provenance). The library stays loaded for the life of the process.
// Throws UsageError for a missing file, std::runtime_error for a library that cannot be loaded,
// is not a GROP plugin, does not match, or fails to register.
void LoadPlugin(MethodRegistry& registry, const std::filesystem::path& library);

}  // namespace grop
