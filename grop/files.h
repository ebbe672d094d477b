// Whole-file I/O with atomic replacement.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace grop {

// Reads the whole file; throws IoError naming the file when it cannot.
std::string ReadFile(const std::filesystem::path& path);

// Writes `content` to a temporary file beside `path`, fsyncs it and renames it over `path`, so a
// killed process leaves either the old file or the new one, never a torn one. Creates missing
// parent folders. Throws IoError naming the file.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view content);

}  // namespace grop
