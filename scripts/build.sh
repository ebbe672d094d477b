#!/usr/bin/env bash
# Configures and builds GROP into build/ (Release, Ninja, warnings as errors).
# BUILD_DIR and BUILD_TYPE override the defaults; GROP_UNITY_BUILD=OFF compiles file by file
# (slower from scratch, faster to rebuild after editing a file; CMakeLists.txt says why).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
BUILD_TYPE=${BUILD_TYPE:-Release}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" -DGROP_WERROR=ON \
  -DGROP_UNITY_BUILD="${GROP_UNITY_BUILD:-ON}" >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)"
