#!/usr/bin/env bash
# The training experiments of README "Making the learned methods learn": each run's exact command.
# Usage: scripts/train_xfeat_experiments.sh RUN [--resume]
#   RUN: ours-xfeat-uniform-neg | ours-xfeat | ours-xfeat-selfpairs | ours-xfeat-selfpairs-shared |
#        ours-xfeat-selfpairs-hard |
#        regress-xfeat | relpose-xfeat
# Outputs go to out/train/RUN/ (not in git). An interrupted run continues with --resume (the
# options must be the ones it started with, which this script guarantees). Needs the training
# lists: `grop make-pairs --protocol synth --split train` and, for ours-xfeat-selfpairs,
# `grop make-pairs --protocol synth --split train --self-pairs-only --out data/grop-synth/train-self.json`
# (ours-xfeat-selfpairs*).
set -euo pipefail
cd "$(dirname "$0")/.."
run=${1:?run name}
shift
grop=build/bin/grop
train=data/grop-synth/grop-synth-train.json
common=(--epochs 8 --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs 128 --inplane-prob 1)
xfeat=(--set encoder=xfeat --set freeze_encoder=true --set input_size=256 --set enc_channels=64)
ours=(--set blocks=2 --set train_hypotheses=256 --set val_hypotheses=4096 --set turns=4
      --set max_gt_deg=180 --inplane-max-deg 45)
case "$run" in
  ours-xfeat-uniform-neg)
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 8 \
      --steps-per-epoch 300 --batch 8 --lr 3e-4 --val-pairs 128 --inplane-prob 1 "${xfeat[@]}" \
      "${ours[@]}" --max-hours 1.4 "$@" ;;
  ours-xfeat)
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" "${common[@]}" "${xfeat[@]}" \
      "${ours[@]}" --set peer_fraction=0.5 --set near_deg=30 --max-hours 1.15 "$@" ;;
  ours-xfeat-selfpairs)
    "$grop" train --method ours --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 4 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.5 --set near_deg=30 --max-hours 0.4 "$@" ;;
  ours-xfeat-selfpairs-shared)
    "$grop" train --method ours --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.5 --set near_deg=30 --shared-turn-prob 1 \
      --max-hours 0.3 "$@" ;;
  ours-xfeat-selfpairs-hard)
    "$grop" train --method ours --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 \
      --set near_deg=30 --max-hours 0.3 "$@" ;;
  regress-xfeat)
    "$grop" train --method regress --pairs "$train" --out "out/train/$run" "${common[@]}" \
      "${xfeat[@]}" --threads 1 --max-hours 1.0 "$@" ;;
  relpose-xfeat)
    "$grop" train --method relpose --pairs "$train" --out "out/train/$run" "${common[@]}" \
      "${xfeat[@]}" --threads 1 --max-hours 1.0 "$@" ;;
  *) echo "unknown run $run" >&2; exit 2 ;;
esac
