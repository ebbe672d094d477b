#!/usr/bin/env bash
# Trains the weights of the ablation variants of `ours` (sweeps/ablation-synth.json,
# sweeps/ablation.json) by the shipped model's recipe and budget (README, "Shipped weights"), with
# only the ablated option changed: stage 1 on self pairs turned in-plane (200 steps of 8,
# scripts/train_xfeat_experiments.sh ours-xfeat-selfpairs-each), then stage 2 on the training
# family from stage 1's weights (3,000 steps of 8, ours-xfeat-each-curriculum). Each variant needs
# its own stage 1, since `attention=false` and `aggregation=false` change the network and the
# masking options change what stage 1 learns. relpose-star is RelPose* (`ours --set head=energy`):
# `relpose`'s energy head on the shipped ours backbone (frozen XFeat at 256 px, 2 blocks;
# `--set encoder=ours`), trained by the same two stages with relpose's objective (the shipped
# relpose's: 8 positives within 15 degrees, a quarter of the negatives near the ground truth and a
# quarter near the batch's others) and the queries turned by U(-180, 180), since the energy head,
# unlike ours' cosine, has no test-time quarter turns to cover the rest of the circle. Its run of
# December 23 did not learn (validation at the identity's level in both stages; README, "Ablation
# variants"), so it is not among the defaults, and the shipped RelPose* weights are still the
# first budget's: name it to run it again, which replaces them when stage 2 finishes.
#
#   scripts/train_ablation_weights.sh [VARIANT ...]   (default: the four ours variants, in order)
#   VARIANT: attention-false | aggregation-false | mask-none | mask-2d | relpose-star
#   THREADS=1 scripts/train_ablation_weights.sh ...   LibTorch threads (default 0: all cores),
#                                                     e.g. one core beside a leaderboard run
#
# The runs go to out/train/ablation-VARIANT-stage{1,2}/ (not in git); a finished stage 2's best
# weights, config.json, train.log and validation curve are copied to
# methods/weights/ours-grop-synth-VARIANT/ (relpose-star: methods/weights/relpose-star-grop-synth/),
# where `grop run --method ours --set OPTION=VALUE` looks for them. A finished stage is skipped
# and an interrupted one resumed (--resume), so the script can be run again in a later session to
# continue. About 0.1 h + 0.9 h per variant on 2 idle cores (README, "Ablation variants").
set -euo pipefail
cd "$(dirname "$0")/.."
grop=${GROP:-build/bin/grop}
train=data/grop-synth/grop-synth-train.json
self=data/grop-synth/train-self.json
[[ -x $grop ]] || { echo "build first: bash scripts/build.sh" >&2; exit 1; }
[[ -f $train ]] || "$grop" make-pairs --protocol synth --split train
[[ -f $self ]] || "$grop" make-pairs --protocol synth --split train --self-pairs-only --out "$self"
variants=("$@")
[[ ${#variants[@]} -gt 0 ]] || variants=(attention-false aggregation-false mask-none mask-2d)
# The shipped ours' options (train_xfeat_experiments.sh: xfeat, ours and the objective).
ours_model=(--set encoder=xfeat --set freeze_encoder=true --set input_size=256 --set enc_channels=64
       --set blocks=2 --set train_hypotheses=256 --set val_hypotheses=50000 --set turns=4
       --set max_gt_deg=180 --inplane-max-deg 45 --set peer_fraction=0.25
       --set near_fraction=0.25 --set near_deg=30 --set positive_samples=8
       --set positive_loss=each)
# RelPose*: the same backbone under relpose's head and objective (train_xfeat_experiments.sh,
# relpose_objective), every query turned by U(-180, 180).
star_model=(--set encoder=ours --set backbone.encoder=xfeat --set freeze_encoder=true
            --set input_size=256 --set enc_channels=64 --set blocks=2 --set positive_samples=8
            --set near_fraction=0.25 --set peer_fraction=0.25 --set near_deg=30)
# finished RUN EPOCHS: whether RUN's train.log reports its last epoch.
finished() { [[ -f $1/train.log ]] && grep -q "^epoch $2 val_acc30" "$1/train.log"; }
resume_of() { [[ -f $1/checkpoint.pt ]] && echo --resume || true; }
# stage RUN EPOCHS OPTION...: trains RUN (variant $v) unless finished, resuming an interrupted one.
stage() {
  local run=$1 epochs=$2
  shift 2
  if finished "$run" "$epochs"; then
    echo "== $v: $run trained"
    return
  fi
  echo "== $v: $run $(resume_of "$run")"
  # shellcheck disable=SC2046  # resume_of prints nothing or one word
  "$grop" train --method "$method" --out "$run" --epochs "$epochs" --batch 8 --lr 3e-4 \
    --threads "${THREADS:-0}" \
    --inplane-prob 1 "${model[@]}" "$@" $(resume_of "$run")
}
for v in "${variants[@]}"; do
  method=ours
  dest=methods/weights/ours-grop-synth-$v
  case $v in
    attention-false) model=("${ours_model[@]}" --set attention=false) ;;
    aggregation-false) model=("${ours_model[@]}" --set aggregation=false) ;;
    mask-none) model=("${ours_model[@]}" --set mask=none) ;;
    mask-2d) model=("${ours_model[@]}" --set mask=2d) ;;
    relpose-star) method=relpose model=("${star_model[@]}")
                  dest=methods/weights/relpose-star-grop-synth ;;
    *) echo "unknown variant '$v' (attention-false, aggregation-false, mask-none, mask-2d," \
            "relpose-star)" >&2
       exit 2 ;;
  esac
  s1=out/train/ablation-$v-stage1
  s2=out/train/ablation-$v-stage2
  stage "$s1" 2 --pairs "$self" --steps-per-epoch 100 --val-pairs 64
  stage "$s2" 12 --pairs "$train" --steps-per-epoch 250 --val-pairs 128 --init "$s1/weights.pt"
  mkdir -p "$dest"
  cp "$s2"/{weights.pt,config.json,train.log,validation.csv,validation.svg} "$dest/"
  cp "$s1/config.json" "$dest/stage1-config.json"
  cp "$s1/train.log" "$dest/stage1-train.log"
  echo "== $v: $dest"
done
