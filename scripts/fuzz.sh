#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/, one per parser of a user's file or a plugin's answer)
# into build-fuzz/ with clang, AddressSanitizer and UndefinedBehaviorSanitizer, and runs each for
# SECONDS (default 30) from its committed seed corpus (tests/fuzz/corpus/<name>/), printing the
# executions each ran. Fails when one finds a crash, a leak, undefined behaviour, an unexpected
# exception or an input that takes over 10 s; the input is then in build-fuzz/findings/<name>/
# (replay it with build-fuzz/fuzz/fuzz_<name> FILE). README, "Fuzzing and sanitizers".
#
#   scripts/fuzz.sh [SECONDS]
#   FUZZERS="npy results" scripts/fuzz.sh 60        # only these
#   SANITIZED_TESTS=grop_core_test scripts/fuzz.sh 30   # also these test programs (CI)
#
# SANITIZED_TESTS names GoogleTest programs (tests/CMakeLists.txt) that are built in the same
# instrumented build (their libraries' objects are the fuzzers' own: one compilation serves both)
# and run before the fuzzers; any sanitizer report fails them. An entry PROGRAM=FILTER runs the
# program with --gtest_filter=FILTER (CI's list, tests/sanitizers/ci_tests.txt, leaves out a few
# long scenarios that way). The build includes the LibTorch methods' libraries and test programs
# (ours, relpose, regress, the XFeat networks and matchers): clang 14 compiles the targets that
# include LibTorch's headers as C++17 (grop_torch_cxx in CMakeLists.txt). Its `grop` has them as
# every build does, in the LibTorch module it opens only for them (grop/torch_module.h), so the
# command-line tests' many starts of `grop` do not load LibTorch (seconds each under ASan) and
# their cases of the learned methods run sanitized, the module's loading included.
#
# The fuzzers run FUZZ_JOBS at a time (default: the cores), each for the full SECONDS. New inputs
# that reach new code go to build-fuzz/corpus/<name>/ (kept between runs, never into the
# repository). BUILD_DIR overrides build-fuzz; FUZZ_CXX the compiler (default clang++-14).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
[[ $seconds =~ ^[0-9]+$ && $seconds -gt 0 ]] || { echo "usage: scripts/fuzz.sh [SECONDS]" >&2; exit 2; }
bash scripts/setup.sh
BUILD_DIR=${BUILD_DIR:-build-fuzz}
jobs=${FUZZ_JOBS:-$(nproc)}
all=(pair_list pair_list_depth depth results provenance sweep_spec options bop views npy weights_config
  exec_answer mesh colmap_text colmap_binary transforms)
read -r -a names <<<"${FUZZERS:-${all[*]}}"
read -r -a tests <<<"${SANITIZED_TESTS:-}"
targets=()
for n in "${names[@]}"; do targets+=("fuzz_$n"); done
programs=()
for t in "${tests[@]}"; do programs+=("${t%%=*}"); done

# -O1 without NDEBUG (assertions on): fast enough to fuzz. -gline-tables-only gives sanitizer
# traces with file and line at a fraction of full debug info's compile time.
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_CXX_COMPILER="${FUZZ_CXX:-clang++-14}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DGROP_FUZZ=ON -DGROP_WITH_TORCH=ON -DGROP_CLI_WITH_TORCH=ON -DGROP_BUILD_TESTS=ON -DGROP_BUILD_BENCHMARKS=OFF \
  -DGROP_WERROR=ON >/dev/null
start=$SECONDS
cmake --build "$BUILD_DIR" -j "$(nproc)" --target "${targets[@]}" "${programs[@]}"
echo "fuzz: built ${#targets[@]} fuzzers ${programs[*]:+and ${programs[*]} }in $((SECONDS - start)) s"

# Runs `FUNC ITEM` for every ITEM in the background, at most FUZZ_JOBS at a time, and waits for
# all of them (each FUNC records its own exit status).
run_all() {
  local func=$1 item running=0
  shift
  for item in "$@"; do
    "$func" "$item" &
    running=$((running + 1))
    if ((running >= jobs)); then
      wait -n || true
      running=$((running - 1))
    fi
  done
  wait
}

# The test programs run FUZZ_JOBS at a time (the command-line ones mostly wait on the `grop`
# processes they start), each into logs/test_NAME.log; a failed one's log is printed whole.
if ((${#tests[@]})); then
  start=$SECONDS
  mkdir -p "$BUILD_DIR/logs"
  test_one() {
    local t=${1%%=*} filter=() rc=0
    [[ $1 == *=* ]] && filter=("--gtest_filter=${1#*=}")
    rm -f "$BUILD_DIR/logs/test_$t.rc"
    (source scripts/sanitizer_options.sh && "$BUILD_DIR/tests/$t" "${filter[@]}") \
      >"$BUILD_DIR/logs/test_$t.log" 2>&1 || rc=$?
    echo "$rc" >"$BUILD_DIR/logs/test_$t.rc"
  }
  run_all test_one "${tests[@]}"
  failed_tests=()
  for t in "${programs[@]}"; do
    rc=$(cat "$BUILD_DIR/logs/test_$t.rc" 2>/dev/null || echo 1)
    summary=$(grep -E '^\[  (PASSED|SKIPPED) +\] [0-9]+ tests?[.,]' "$BUILD_DIR/logs/test_$t.log" | tr -s ' ' | paste -sd ' ')
    if ((rc == 0)); then
      echo "fuzz: sanitized $t: ${summary}"
    else
      failed_tests+=("$t")
      echo "fuzz: sanitized $t FAILED (exit $rc); its log:" >&2
      cat "$BUILD_DIR/logs/test_$t.log" >&2
    fi
  done
  if ((${#failed_tests[@]})); then
    echo "fuzz: sanitized tests failed: ${failed_tests[*]}" >&2
    exit 1
  fi
  echo "fuzz: sanitized tests ${programs[*]} passed in $((SECONDS - start)) s, ${jobs} at a time"
fi

# Sanitizer reports end a fuzzer's run with a stack trace; leaks are checked after every input.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

# One fuzzer: its exit status in logs/fuzz_NAME.rc (the runs go FUZZ_JOBS at a time).
fuzz_one() {
  local n=$1 corpus=$BUILD_DIR/corpus/$1 findings=$BUILD_DIR/findings/$1
  local log=$BUILD_DIR/logs/fuzz_$1.log rc=0
  mkdir -p "$corpus" "$findings" "$(dirname "$log")"
  rm -f "$BUILD_DIR/logs/fuzz_$n.rc"
  # The first corpus folder receives new inputs; the committed seeds are read only.
  "$BUILD_DIR/fuzz/fuzz_$n" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$corpus" "tests/fuzz/corpus/$n" \
    >"$log" 2>&1 || rc=$?
  echo "$rc" >"$BUILD_DIR/logs/fuzz_$n.rc"
}
start=$SECONDS
run_all fuzz_one "${names[@]}"
passed=0
failed=0
for n in "${names[@]}"; do
  log=$BUILD_DIR/logs/fuzz_$n.log
  rc=$(cat "$BUILD_DIR/logs/fuzz_$n.rc" 2>/dev/null || echo 1)
  execs=$(awk '/^stat::number_of_executed_units:/ {print $2}' "$log")
  secs=$(awk '/^stat::average_exec_per_sec:/ {e = $2} END {print e}' "$log")
  if ((rc == 0)); then
    passed=$((passed + 1))
    printf 'fuzz: %-15s ok: %s executions in %s s (%s/s)\n' "$n" "${execs:-?}" "$seconds" "${secs:-?}"
  else
    failed=$((failed + 1))
    printf 'fuzz: %-15s FAILED (exit %d) after %s executions; input in %s, log %s:\n' "$n" "$rc" \
      "${execs:-?}" "$BUILD_DIR/findings/$n" "$log"
    grep -E 'ERROR|BUG|runtime error|SUMMARY|uncaught|terminate|what\(\)' "$log" | head -20 || true
  fi
done
echo "fuzz: ${passed} passed, ${failed} failed; the runs took $((SECONDS - start)) s, ${jobs} at a time"
((failed == 0))
