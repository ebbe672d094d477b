#!/usr/bin/env bash
# The README's main command: installs what is needed, builds, and runs the main job on the
# built-in default data, GROP-Synth (no download):
#   1. `grop make-pairs` renders the 128 unseen procedural test objects (12 views each, cached in
#      data/grop-synth/) and writes the published lists into pairs/lists/ (their hashes must equal
#      the ones in pairs/README.md);
#   2. every built-in method that needs no training runs on the mini list (512 pairs, 4 per
#      object), and the learned methods (ours, relpose, regress) whose weights are shipped;
#   3. `grop eval` prints each method's figures and `grop report` writes the leaderboard, curves
#      and HTML page into out/main/report/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
grop=build/bin/grop
out=out/main
list=pairs/lists/grop-synth-mini.json
mkdir -p "$out"
"$grop" make-pairs
"$grop" pairs info "$list" > "$out/pairs-info.txt"
methods=(identity random sparse dense inplane xfeat-lg xfeat-dense)
# The learned methods whose shipped weights are present (methods/weights/<method>-grop-synth/).
for m in ours relpose regress; do
  [[ -f methods/weights/$m-grop-synth/weights.pt ]] && methods+=("$m")
done
results=()
for m in "${methods[@]}"; do
  # --resume: a rerun continues where an interrupted one stopped, and skips finished methods.
  "$grop" run --method "$m" --pairs "$list" --out "$out/$m.csv" --resume
  echo "== $m"
  "$grop" eval --pairs "$list" --results "$out/$m.csv" | tail -3
  results+=("$out/$m.csv")
done
"$grop" report --results "${results[@]}" --out "$out/report"
# The published leaderboard (reports/leaderboard/): what this command measured, byte for byte.
mkdir -p reports/leaderboard
for f in leaderboard.csv leaderboard.md significance.csv; do
  cp "$out/report/$f" "reports/leaderboard/grop-synth-mini.$f"
done
echo "report: $out/report/index.html; leaderboard: reports/leaderboard/"
