#include "grop/version.h"

#include "grop/version_info.h"  // generated at build time by cmake/version_stamp.cmake

#ifndef GROP_BUILD_TYPE
#define GROP_BUILD_TYPE "unknown"
#endif

namespace grop {

std::string VersionString() {
  return GROP_VERSION_STRING;
}
std::string GitRevision() {
  return GROP_GIT_REVISION;
}
std::string BuildType() {
  return GROP_BUILD_TYPE;
}
std::string VersionLine() {
  return "grop " + VersionString() + " (git " + GitRevision() + ", " + BuildType() + ")";
}

}  // namespace grop
