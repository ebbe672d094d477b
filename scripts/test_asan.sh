#!/usr/bin/env bash
# The test suite built with AddressSanitizer and UndefinedBehaviorSanitizer (README, "Fuzzing and
# sanitizers"), in build-asan/. Any report (a heap overflow, a use after free, a leak, signed
# overflow, a bad cast, ...) fails the test that made it.
#
#   scripts/test_asan.sh          # the test programs that do not link LibTorch (see below)
#   SANITIZE_ALL=1 scripts/test_asan.sh   # every target and the whole ctest suite (-LE slow)
#
# By default it builds and runs the suites of grop_core, grop_pairs, grop_renderers and
# grop_baselines: the parsers, geometry, evaluation, protocols, renderer and classical matchers.
# Everything that links LibTorch (the learned methods, the `grop` binary and so every CLI test)
# is left out by default (CI's clang stage, scripts/fuzz.sh, runs the LibTorch programs and the
# CLI tests on a `grop` without the LibTorch methods). SANITIZE_ALL=1 runs all 347 tests of the
# suite (-LE slow) instrumented: on 2 idle cores the build took 910 s and the tests 972 s
# (December 17; no report), more than CI's 30 minutes hold beside the normal build, so CI runs
# the programs of tests/sanitizers/ci_tests.txt (.ci/run); this is the run that also sanitizes
# what that list leaves out (grop train, the LibTorch methods through grop, five long cases).
# BUILD_DIR overrides build-asan; CXX picks the compiler (default: the system's, as build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR=${BUILD_DIR:-build-asan}
subset=(grop_core_test grop_pairs_test grop_renderers_test grop_baselines_test)
# -O1 -g, assertions on: sanitizer reports with readable traces at a tolerable speed.
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DGROP_SANITIZE=address,undefined \
  -DGROP_BUILD_BENCHMARKS=OFF -DGROP_WERROR=ON >/dev/null
source scripts/sanitizer_options.sh
start=$SECONDS
if [[ ${SANITIZE_ALL:-0} == 1 ]]; then
  cmake --build "$BUILD_DIR" -j "$(nproc)"
  echo "test_asan: built everything in $((SECONDS - start)) s"
  start=$SECONDS
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" -LE slow
else
  cmake --build "$BUILD_DIR" -j "$(nproc)" --target "${subset[@]}"
  echo "test_asan: built ${subset[*]} in $((SECONDS - start)) s"
  start=$SECONDS
  # These programs directly (ctest would also list the tests of the targets not built).
  failed=()
  for t in "${subset[@]}"; do "$BUILD_DIR/tests/$t" || failed+=("$t"); done
  if ((${#failed[@]})); then
    echo "test_asan: failed: ${failed[*]}" >&2
    exit 1
  fi
fi
echo "test_asan: tests ran in $((SECONDS - start)) s"
