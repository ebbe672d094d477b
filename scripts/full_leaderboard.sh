#!/usr/bin/env bash
# The full-list leaderboard (reports/leaderboard/grop-synth-test.*): every built-in method on the
# published test list pairs/lists/grop-synth-test.json (8,118 pairs of the 128 unseen objects)
# with its defaults and shipped weights, then `grop report`, and the three published files copied
# into reports/leaderboard/. LIST=pairs/lists/NAME.json does the same for another published list
# (reports/leaderboard/NAME.* and NAME/; the real LM-O list, lmo-mini, takes about 9 minutes and
# needs ../shared/data/lmo-mini, the root its pairs name). The full list takes hours on 2 cores
# (ours about 1.5 pairs/s on 2 threads of an idle AMD EPYC, so 1.5 h, and 1.2 s a pair on 2
# threads of an AVX2 machine, so 2.7 h; the rest about 2.5 h together), so each method runs
# with --resume: a killed
# or interrupted run, or a new session, continues where it stopped by running this command again,
# and a finished method is skipped (its results file is complete).
#
# The per-pair results are published beside the leaderboard, in
# reports/leaderboard/grop-synth-test/M.{csv,json} (RESULTS overrides the folder): a researcher
# compares a new method with every published one, paired tests included, without rerunning them
# (`grop report --results mine.csv reports/leaderboard/grop-synth-test/*.csv`), and a run that
# spans sessions continues from what was committed, since a machine's out/ may not survive.
# A file whose provenance (M.json) does not say "complete" is a partial run, to be resumed.
#
#   scripts/full_leaderboard.sh                 # every method, cheapest first
#   METHODS="relpose regress" scripts/full_leaderboard.sh   # only these runs; the report still
#                                               # needs every method's results in the folder
#   LIST=pairs/lists/lmo-mini.json scripts/full_leaderboard.sh   # the real LM-O pairs
#   THREADS=1 scripts/full_leaderboard.sh       # one core (beside a training), default: all;
#                                               # the LibTorch methods (ours, relpose, regress)
#                                               # get it as their own threads (grop run --threads)
#   JOBS=2 scripts/full_leaderboard.sh          # two methods at once, each on nproc / 2 threads
#                                               # (each method's progress in out/full/NAME/M.log)
#
# Side by side pays only where a method's threads scale poorly (compare its results' time_s
# column at each thread count). Threads are speed-only: a run may resume with another THREADS
# or JOBS.
# Needs the build (scripts/build.sh) and the test renders (`grop make-pairs`).
set -euo pipefail
cd "$(dirname "$0")/.."
grop=build/bin/grop
list=${LIST:-pairs/lists/grop-synth-test.json}
name=$(basename "$list" .json)
out=${RESULTS:-reports/leaderboard/$name}
logs=out/full/$name
all=(identity inplane sparse dense xfeat-lg regress relpose xfeat-dense ours)
read -r -a methods <<<"${METHODS:-${all[*]}}"
jobs=${JOBS:-1}
threads=${THREADS:-$(( $(nproc) / jobs > 0 ? $(nproc) / jobs : 1 ))}
mkdir -p "$out" "$logs"
complete() { [[ -f $out/$1.json ]] && grep -q '"status": *"complete"' "$out/$1.json"; }
run_one() {
  # A complete file is left as it is: resuming it would add an empty session to its published
  # provenance and record the options of today's build (new options' defaults, the threads).
  if complete "$1"; then
    echo "== $1: complete"
    return
  fi
  echo "== $1 ($(date -u +%H:%M))"
  "$grop" run --method "$1" --pairs "$list" --out "$out/$1.csv" --threads "$threads" --resume
}
if ((jobs <= 1)); then
  for m in "${methods[@]}"; do run_one "$m"; done
else
  # At most `jobs` methods at a time; a failed method fails the script after the others finish.
  pids=()
  failed=0
  for m in "${methods[@]}"; do
    while (($(jobs -rp | wc -l) >= jobs)); do wait -n || failed=1; done
    run_one "$m" >"$logs/$m.log" 2>&1 &
    pids+=("$!")
  done
  for p in "${pids[@]}"; do wait "$p" || failed=1; done
  ((failed == 0)) || { echo "full_leaderboard: a method failed (see $logs/*.log)" >&2; exit 1; }
fi
results=()
for m in "${all[@]}"; do
  if ! complete "$m"; then
    echo "full_leaderboard: $out/$m.csv is not complete yet; no report (run this again)" >&2
    exit 0
  fi
  results+=("$out/$m.csv")
done
"$grop" report --results "${results[@]}" --out "$logs/report" --no-plots
mkdir -p reports/leaderboard
for f in leaderboard.csv leaderboard.md significance.csv; do
  cp "$logs/report/$f" "reports/leaderboard/$name.$f"
done
echo "leaderboard: reports/leaderboard/$name.*"
