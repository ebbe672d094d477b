#!/usr/bin/env bash
# Can `ours` learn image-conditioned rotations at all, with the shipped model's sizes? Trains it
# on the first 5 objects of the GROP-Synth training family (4 trained, the 5th held out for
# validation), 400 steps of 8 pairs (about 12 passes over the 266 training pairs), then scores
# its rotations on the trained objects' own pairs and on the held-out object's, next to the
# identity. A model that beats the identity on the trained pairs but not on the held-out ones
# fits and does not yet generalise: the budget, not the verifier, is what limits it.
#
#   scripts/overfit_check.sh        (about 25 minutes on 2 idle cores; GROP=path overrides the binary)
#
# Output in out/experiments/overfit5/; a finished training there is not redone.
set -euo pipefail
cd "$(dirname "$0")/.."
grop=${GROP:-build/bin/grop}
[[ -x $grop ]] || { echo "build first: bash scripts/build.sh" >&2; exit 1; }
list=data/grop-synth/grop-synth-train.json
[[ -f $list ]] || "$grop" make-pairs --protocol synth --split train
out=out/experiments/overfit5
mkdir -p "$out"

# The subset lists: all 5 objects (training, with the last held out), the 4 trained, the 5th.
python3 - "$list" "$out" <<'EOF'
import json, sys
src, out = sys.argv[1], sys.argv[2]
d = json.load(open(src))
objs = sorted({p["object"] for p in d["pairs"]})[:5]
for name, keep in (("all", objs), ("trained", objs[:4]), ("held-out", objs[4:])):
    s = dict(d, name="grop-synth-overfit5-" + name,
             pairs=[p for p in d["pairs"] if p["object"] in keep])
    s.pop("sha256", None)
    s.pop("count", None)
    json.dump(s, open(f"{out}/{name}.unsealed.json", "w"))
EOF
for part in all trained held-out; do
  "$grop" pairs seal "$out/$part.unsealed.json" "data/grop-synth/overfit5-$part.json"
  rm "$out/$part.unsealed.json"
done

if ! grep -q "^epoch 4 val_acc30" "$out/model/train.log" 2>/dev/null; then
  resume=()
  [[ -f $out/model/checkpoint.pt ]] && resume=(--resume)
  "$grop" train --method ours --pairs data/grop-synth/overfit5-all.json --out "$out/model" \
    --epochs 4 --steps-per-epoch 100 --batch 8 --lr 3e-4 --decay-at 1.0 --val-pairs 64 \
    --val-objects 1 --threads 1 --set blocks=2 --set train_hypotheses=256 \
    --set val_hypotheses=4096 "${resume[@]}"
fi

for part in trained held-out; do
  pairs=data/grop-synth/overfit5-$part.json
  "$grop" run --method ours --set checkpoint="$out/model/checkpoint.pt" \
    --set search=coarse-to-fine --pairs "$pairs" --out "$out/ours-$part.csv" --quiet --resume
  "$grop" run --method identity --pairs "$pairs" --out "$out/identity-$part.csv" --quiet --resume
  for m in ours identity; do
    echo "== $m on the $part objects"
    "$grop" eval --pairs "$pairs" --results "$out/$m-$part.csv" | tail -2
  done
done
