#!/usr/bin/env bash
# The README's main command: installs what is needed, builds, and runs the main job on the
# built-in default data.
#
# Until the renderer and `grop make-pairs` land, the main job is the evaluation path end to end:
# a pair list and results written by another tool (examples/foreign_list.py, Python standard
# library only) are sealed, inspected and scored. Outputs go to out/example/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
grop=build/bin/grop
out=out/example
mkdir -p "$out"
python3 examples/foreign_list.py "$out"
"$grop" pairs seal "$out/foreign-pairs.json" "$out/pairs.json"
"$grop" pairs info "$out/pairs.json"
"$grop" eval --pairs "$out/pairs.json" --results "$out/foreign-results.csv"
"$grop" eval --pairs "$out/pairs.json" --results "$out/foreign-results.csv" --json > "$out/eval.json"
echo "wrote $out/eval.json"
"$grop" report --results "$out/foreign-results.csv" --pairs "$out/pairs.json" --out "$out/report"
