#!/usr/bin/env bash
# Trains the weights of the ablation variants of `ours` (sweeps/ablation.json) with exactly the
# shipped model's command and budget (README, "Training and shipped weights"): the same list,
# split, seed, schedule and 1,200 steps of 8 pairs; only the ablated option differs. Each variant
# goes to methods/weights/ours-grop-synth-<option>-<value>/, where `grop run --method ours --set
# <option>=<value>` looks for it.
#
#   scripts/train_ablation_weights.sh [VARIANT ...]   (default: all four, in this order)
#   VARIANT: attention-false | aggregation-false | mask-none | mask-2d
#
# A variant whose weights.pt exists and whose train.log ends its last epoch is skipped; one with
# a checkpoint.pt (an interrupted run) is resumed with --resume. About 40 minutes each on 2 idle
# cores. --max-hours is generous on purpose: the budget is the step count, not the wall time.
# --val-inplane off: the shipped weights were chosen on unturned validation pairs (they predate
# the option), and the variants must be chosen the same way to compare with them.
set -euo pipefail
cd "$(dirname "$0")/.."
grop=${GROP:-build/bin/grop}
list=data/grop-synth/grop-synth-train.json
[[ -x $grop ]] || { echo "build first: bash scripts/build.sh" >&2; exit 1; }
[[ -f $list ]] || "$grop" make-pairs --protocol synth --split train
variants=("$@")
[[ ${#variants[@]} -gt 0 ]] || variants=(attention-false aggregation-false mask-none mask-2d)
for v in "${variants[@]}"; do
  case $v in
    attention-false) set_opt=(--set attention=false) ;;
    aggregation-false) set_opt=(--set aggregation=false) ;;
    mask-none) set_opt=(--set mask=none) ;;
    mask-2d) set_opt=(--set mask=2d) ;;
    *) echo "unknown variant '$v' (attention-false, aggregation-false, mask-none, mask-2d)" >&2
       exit 2 ;;
  esac
  out=methods/weights/ours-grop-synth-$v
  if [[ -f $out/weights.pt && -f $out/train.log ]] && grep -q "^epoch 6 val_acc30" "$out/train.log"; then
    echo "== $v: trained ($out)"
    continue
  fi
  resume=()
  [[ -f $out/checkpoint.pt ]] && resume=(--resume)
  echo "== $v -> $out ${resume[*]}"
  "$grop" train --method ours --pairs "$list" --out "$out" --epochs 6 --steps-per-epoch 200 \
    --batch 8 --lr 3e-4 --val-pairs 128 --set blocks=2 --set train_hypotheses=256 \
    --set val_hypotheses=4096 "${set_opt[@]}" --max-hours 6 --val-inplane off "${resume[@]}"
done
