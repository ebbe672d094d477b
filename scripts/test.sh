#!/usr/bin/env bash
# The README's test command: installs what is needed, builds, and runs the whole test suite.
# Tests labelled "slow" run too when GROP_SLOW_TESTS=1.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
label=()
[[ ${GROP_SLOW_TESTS:-0} == 1 ]] || label=(-LE slow)
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" "${label[@]}"
