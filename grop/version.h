// Program version and the git revision it was built from.
#pragma once

#include <string>

namespace grop {

std::string VersionString();  // "0.1.0"
std::string GitRevision();    // `git describe --always --dirty` at build time, or "unknown"
std::string BuildType();      // CMAKE_BUILD_TYPE
// "grop 0.1.0 (git abc123def456, Release)"
std::string VersionLine();

}  // namespace grop
