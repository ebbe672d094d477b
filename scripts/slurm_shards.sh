#!/usr/bin/env bash
# Spreads one `grop run` over a Slurm cluster as a job array: task I of N runs shard I/N into its
# own results file; a dependent job merges them when every task has finished.
#
#   METHOD=random PAIRS=pairs/lists/synth.json OUT=out/random N=8 scripts/slurm_shards.sh
#   # optional: SET="seed=3 delay_ms=0"  THREADS=4  PARTITION=cpu  TIME=04:00:00
#
# A shard is "the pairs whose index in the list is I modulo N" (0 <= I < N): it is the same set
# on every machine. Every task passes --resume, so a task that Slurm requeues (preemption, node
# failure) continues where it stopped instead of starting over or refusing the existing file.
# The merge checks that the shards cover the list exactly once and that all come from the same
# method, options and list; it refuses otherwise, naming the problem, and can be rerun by hand:
#   build/bin/grop merge --out "$OUT/all.csv" "$OUT"/shard-*.csv
set -euo pipefail
cd "$(dirname "$0")/.."

: "${METHOD:?set METHOD}" "${PAIRS:?set PAIRS}" "${OUT:?set OUT}" "${N:?set N (number of shards)}"
THREADS=${THREADS:-2}
TIME=${TIME:-04:00:00}
GROP=${GROP:-$PWD/build/bin/grop}
mkdir -p "$OUT"

sets=()
for kv in ${SET:-}; do sets+=(--set "$kv"); done

part=()
[[ -n ${PARTITION:-} ]] && part=(--partition "$PARTITION")

# The array job: one task per shard.
array_id=$(sbatch --parsable "${part[@]}" --job-name "grop-$METHOD" --array "0-$((N - 1))" \
  --cpus-per-task "$THREADS" --time "$TIME" --requeue --output "$OUT/shard-%a.slurm.log" \
  --wrap "$(printf '%q ' "$GROP" run --method "$METHOD" --pairs "$PAIRS" \
            --out "$OUT/shard-\$SLURM_ARRAY_TASK_ID-of-$N.csv" --shard "\$SLURM_ARRAY_TASK_ID/$N" \
            --threads "$THREADS" --resume "${sets[@]}" | sed 's/\\\$/$/g')")
echo "submitted array job $array_id ($N shards)"

# The merge, once every task succeeded.
files=()
for ((i = 0; i < N; i++)); do files+=("$OUT/shard-$i-of-$N.csv"); done
merge_id=$(sbatch --parsable "${part[@]}" --job-name "grop-merge-$METHOD" \
  --dependency "afterok:$array_id" --time 00:30:00 --output "$OUT/merge.slurm.log" \
  --wrap "$(printf '%q ' "$GROP" merge --out "$OUT/all.csv" "${files[@]}")")
echo "submitted merge job $merge_id -> $OUT/all.csv"
