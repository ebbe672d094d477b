# The sanitizers' run-time options for GROP's instrumented test programs, in one place: sourced
# by scripts/test_asan.sh and scripts/fuzz.sh (SANITIZED_TESTS). Options already in the
# environment win. Any report fails the program that made it (UBSan halts; ASan and LSan exit
# non-zero).
_grop_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1}
# Leaks inside Debian's OSMesa are not ours (tests/sanitizers/lsan.supp says why).
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$_grop_root/tests/sanitizers/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
unset _grop_root
