#!/usr/bin/env bash
# The training experiments of docs/experiments.md ("Making the learned methods learn"): each run's
# exact command.
# Usage: scripts/train_xfeat_experiments.sh RUN [--resume]
#   RUN: ours-xfeat-uniform-neg | ours-xfeat | ours-xfeat-selfpairs | ours-xfeat-selfpairs-shared |
#        ours-xfeat-selfpairs-hard | ours-xfeat-selfpairs-sampled | ours-xfeat-selfpairs-mined |
#        ours-xfeat-selfpairs-each | ours-xfeat-selfpairs-each-mined | ours-xfeat-each |
#        ours-xfeat-each-curriculum | ours-lmo-finetune | ours-lmo-render | ours-occlude-finetune | ours-occlude |
#        ours-occlude25 | ours-occlude-stage2 | ours-vc-finetune | ours-vc-stage1 | ours-vc-stage2 |
#        ours-appearance-finetune | ours-appearance-occlude-finetune | ours-photo-finetune |
#        ours-sh3d-finetune | ours-appearance-encoder-finetune | ours-mix-stage2 |
#        ours-appearance-wide-finetune | ours-fast4096-stage2 | ours-vc-appearance-finetune |
#        regress-xfeat | relpose-xfeat | relpose-xfeat-selfpairs-each |
#        relpose-xfeat-selfpairs-gt | relpose-xfeat-selfpairs-hard | relpose-xfeat-each-curriculum |
#        relpose-xfeat-hard-curriculum | regress-xfeat-3k | relpose-xfeat-corr-selfpairs |
#        regress-xfeat-corr-selfpairs | relpose-xfeat-corr-curriculum |
#        regress-xfeat-corr-curriculum | relpose-xfeat-match-selfpairs |
#        regress-xfeat-match-selfpairs | relpose-xfeat-match-curriculum |
#        regress-xfeat-match-curriculum | regress-xfeat-match-45 | regress-xfeat-match-45-180 |
#        regress-xfeat-match-t05-lr1e3 | regress-xfeat-turns-selfpairs |
#        regress-xfeat-turns-curriculum | regress-xfeat-turns-curriculum-val512 |
#        regress-xfeat-turns16-selfpairs | regress-xfeat-turns16-curriculum |
#        relpose-xfeat-match16-selfpairs | relpose-xfeat-match16-curriculum |
#        relpose-xfeat-match-pd5-selfpairs |
#        relpose-xfeat-match-pd5-curriculum | relpose-xfeat-match-pd7-selfpairs |
#        relpose-xfeat-match-pd7-curriculum | relpose-xfeat-match-stage3 |
#        relpose-xfeat-match-stage3-lr1e4
# Outputs go to out/train/RUN/ (not in git). An interrupted run continues with --resume (the
# options must be the ones it started with, which this script guarantees). Needs the training
# lists: `grop make-pairs --protocol synth --split train` and, for ours-xfeat-selfpairs,
# `grop make-pairs --protocol synth --split train --self-pairs-only --out data/grop-synth/train-self.json`
# (ours-xfeat-selfpairs*); for ours-lmo-finetune, the LM-O training objects' list:
# `grop make-pairs --protocol lmo --root ../shared/data/lmo-mini --split train
#  --pairs-per-object 250 --out data/lmo/lmo-train.json`; for ours-lmo-render, renders of the LM-O
# training meshes near their real poses over the real frames (docs/experiments.md, "Real LM-O"):
# `python3 scripts/lmo_render_poses.py --root ../shared/data/lmo-mini --out data/lmo-render/poses.json`,
# `grop render --meshes data/lmo-render/meshes --poses data/lmo-render/poses.json
#  --background images:../shared/data/lmo-mini/test/000002/rgb --out data/lmo-render/views`
# (data/lmo-render/meshes/NAME.ply: links to the training objects' models), then
# `grop make-pairs --protocol objaverse --root data/lmo-render/views --split train --test-objects 0
#  --no-inplane --pairs 4000 --out data/lmo-render/train.json`.
set -euo pipefail
cd "$(dirname "$0")/.."
run=${1:?run name}
shift
# GROP=path/to/grop runs a frozen copy of the binary (a long run beside an edited build).
grop=${GROP:-build/bin/grop}
train=data/grop-synth/grop-synth-train.json
common=(--epochs 8 --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs 128 --inplane-prob 1)
xfeat=(--set encoder=xfeat --set freeze_encoder=true --set input_size=256 --set enc_channels=64)
ours=(--set blocks=2 --set train_hypotheses=256 --set val_hypotheses=4096 --set turns=4
      --set max_gt_deg=180 --inplane-max-deg 45)
# Stage 2 of the shipped weights (ours-xfeat-each-curriculum): its schedule, the model and its
# objective; the runs that repeat the stage with one change (ours-occlude-stage2, ours-vc-stage2,
# ours-mix-stage2) add only that change and their --init.
stage2=(--epochs 12 --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs 128 --inplane-prob 1
        "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25
        --set near_deg=30 --set positive_samples=8 --set positive_loss=each
        --set val_hypotheses=50000)
# The occluder fine-tunes (ours-occlude-finetune, ours-occlude, ours-occlude25): stage 2's options
# from the shipped weights at lr 1e-4 (--epochs and --occlude-prob are the runs' own).
occlude=(--steps-per-epoch 250 --batch 8 --lr 1e-4 --val-pairs 128 --inplane-prob 1 "${xfeat[@]}"
         "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 --set near_deg=30
         --set positive_samples=8 --set positive_loss=each --set val_hypotheses=50000
         --init methods/weights/ours-grop-synth/weights.pt)
# The learned baselines on pair features that compare the views' cells (pair_encoder.h):
# FEATURE is correlation (the cosines of every reference cell with every cell of the query turned
# by 0, 90, 180, 270 degrees) or matches (per turn and reference cell, the expected position of
# its match and its best cosine). Stage 1: self pairs turned U(-180, 180), relpose with
# relpose-xfeat-selfpairs-hard's objective; stage 2 (*_curriculum FEATURE STAGE1 ...): ours'
# budget on the training family, --init from stage 1, as relpose-xfeat-hard-curriculum and
# regress-xfeat-3k.
relpose_objective=(--set positive_samples=8 --set near_fraction=0.25 --set peer_fraction=0.25
                   --set near_deg=30)
relpose_cells_selfpairs() {
  local feature=$1
  shift
  "$grop" train --method relpose --pairs data/grop-synth/train-self.json --out "out/train/$run" \
    --epochs "${epochs:-4}" --steps-per-epoch 100 --batch 8 --lr "${lr:-3e-4}" --val-pairs 64 \
    --inplane-prob 1 "${xfeat[@]}" --set pair_feature="$feature" "${relpose_objective[@]}" \
    --threads 1 "$@"
}
regress_cells_selfpairs() {
  local feature=$1
  shift
  "$grop" train --method regress --pairs data/grop-synth/train-self.json --out "out/train/$run" \
    --epochs 4 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
    "${xfeat[@]}" --set pair_feature="$feature" --threads 1 "$@"
}
relpose_cells_curriculum() {
  local feature=$1 stage1=$2
  shift 2
  "$grop" train --method relpose --pairs "$train" --out "out/train/$run" --epochs 12 \
    --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs "${val_pairs:-128}" --inplane-prob 1 \
    "${xfeat[@]}" --set pair_feature="$feature" "${relpose_objective[@]}" --threads 1 \
    --init "out/train/$stage1/weights.pt" "$@"
}
regress_cells_curriculum() {
  local feature=$1 stage1=$2
  shift 2
  "$grop" train --method regress --pairs "$train" --out "out/train/$run" --epochs 12 \
    --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs "${val_pairs:-128}" --inplane-prob 1 "${xfeat[@]}" \
    --set pair_feature="$feature" --threads 1 --init "out/train/$stage1/weights.pt" "$@"
}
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
  ours-xfeat-selfpairs-sampled)
    # As ours-xfeat-selfpairs-hard, with 8 positives sampled within 15 degrees of the ground truth
    # in place of the exact ground truth.
    "$grop" train --method ours --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 \
      --set near_deg=30 --set positive_samples=8 --max-hours 0.3 "$@" ;;
  ours-xfeat-selfpairs-mined)
    # As ours-xfeat-selfpairs-sampled, with a quarter of the hypotheses mined: the model's own
    # best-scoring of 4,096 uniform rotations beyond 15 degrees of the ground truth.
    "$grop" train --method ours --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 \
      --set near_deg=30 --set positive_samples=8 --set mined_fraction=0.25 --max-hours 0.4 "$@" ;;
  ours-xfeat-selfpairs-each)
    # 8 positives sampled within 15 degrees, each of them held above the negatives
    # (positive_loss=each), so that the score is high over 15 degrees about the ground truth;
    # validated as inference searches (50,000 hypotheses shared by the 4 turns).
    "$grop" train --method ours --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 \
      --set near_deg=30 --set positive_samples=8 --set positive_loss=each \
      --set val_hypotheses=50000 --max-hours 0.5 "$@" ;;
  ours-xfeat-selfpairs-each-mined)
    # As ours-xfeat-selfpairs-each, with a quarter of the hypotheses mined.
    "$grop" train --method ours --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 \
      --set near_deg=30 --set positive_samples=8 --set positive_loss=each \
      --set mined_fraction=0.25 --set val_hypotheses=50000 --max-hours 0.6 "$@" ;;
  ours-xfeat-each)
    # The training family (out-of-plane pairs, every query turned up to +-45 for the 4 test-time
    # turns) with the smallest case's fix: 8 sampled positives, each held above the negatives.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 12 \
      --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs 128 --inplane-prob 1 "${xfeat[@]}" \
      "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 --set near_deg=30 \
      --set positive_samples=8 --set positive_loss=each --set val_hypotheses=50000 "$@" ;;
  ours-xfeat-each-curriculum)
    # ours-xfeat-each started from the smallest case's weights (ours-xfeat-selfpairs-each: in-plane
    # turns of self pairs, 200 steps), a curriculum from in-plane to out-of-plane rotations.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" "${stage2[@]}" \
      --init out/train/ours-xfeat-selfpairs-each/weights.pt "$@" ;;
  ours-occlude-stage2)
    # Stage 2 of the shipped weights (ours-xfeat-each-curriculum, from the same stage 1 weights)
    # with occluders throughout, each view with probability 0.25, instead of a fine-tune of
    # weights trained without them (ours-occlude*, which traded synthetic for real accuracy;
    # docs/experiments.md, end of "Real LM-O"). Every epoch's weights are kept (--keep-epochs),
    # to be chosen on both held-out lists.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" "${stage2[@]}" \
      --occlude-prob 0.25 --keep-epochs --init out/train/ours-xfeat-selfpairs-each/weights.pt "$@" ;;
  ours-occlude-finetune)
    # The shipped weights' stage 2 recipe continued on the same GROP-Synth training family with
    # occluders: each view, with probability 0.5, gets another training view's object pasted over
    # it (--occlude-prob; grop/learn/data.h). On real LM-O, ours is level with the identity on the
    # views seen whole and far below it on the occluded ones (README, "Real LM-O"), and renders of
    # one whole object never show occlusion. lr 1e-4 (a third of stage 2's), 6 epochs of 250 steps;
    # validation on the usual held-out synthetic objects, not occluded.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 6 \
      "${occlude[@]}" --occlude-prob 0.5 "$@" ;;
  ours-occlude)
    # ours-occlude-finetune at the length its first epoch showed (docs/experiments.md, end of
    # "Real LM-O": epoch 1 of that run was the best on the LM-O training objects' real crops): 2
    # epochs. The learning rate drops tenfold after ceil(0.8 x epochs) epochs, so not within these
    # two: both equal that run's first two, draw for draw, and weights.pt (the best synthetic
    # validation) is its epoch 1, with this run's own command, log and configuration.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --occlude-prob 0.5 "$@" ;;
  ours-occlude25)
    # ours-occlude with each view occluded with probability 0.25, not 0.5: at 0.5 the first
    # epoch lifted real LM-O (Acc@30 19.0 against 14.3, turns=1) but cost 3.5 points on held-out
    # synthetic pairs (docs/experiments.md, end of "Real LM-O"); this measures whether fewer
    # occluded views keep the first and lose less of the second.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --occlude-prob 0.25 "$@" ;;
  ours-vc-finetune)
    # The shipped weights' stage 2 recipe continued on the same training family (the occluder
    # fine-tunes' options, no occluders) with the ground truths between the crops' virtual cameras
    # (--virtual-camera; grop/virtual_camera.h): the shipped weights learned the renders' small
    # offsets from the real cameras' rotations, so `--set virtual_camera=true` costs them 0.6
    # points of the full list (README, "Off-centre crops"). 2 epochs, every epoch kept; run the
    # weights with --set virtual_camera=true.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --virtual-camera --keep-epochs "$@" ;;
  ours-appearance-finetune)
    # The shipped weights' stage 2 recipe continued on the same training family (the occluder
    # fine-tunes' options, no occluders) with the look of real crops: natural images behind half
    # the views instead of procedural noise (--backgrounds; data/backgrounds/ from
    # scripts/natural_backgrounds.sh, the stand-in for the paper's COCO) and, on half the views,
    # colour jitter, blur and pixel noise (--photometric-prob 0.5; grop/learn/data.h). GROP-Synth's
    # renders are clean over black or smooth noise; LM-O's crops are dim, blurred, noisy and
    # cluttered. 2 epochs, every epoch kept.
    [[ -d data/backgrounds ]] || bash scripts/natural_backgrounds.sh
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --backgrounds data/backgrounds --photometric-prob 0.5 --keep-epochs "$@" ;;
  ours-vc-appearance-finetune)
    # ours-appearance-finetune in the virtual cameras' frame (--virtual-camera, as
    # ours-vc-finetune): the two fine-tunes that had lifted ours most on real LM-O crops, the
    # frame (lmo-mini.json with turns=1 and virtual_camera=true: 18.0 -> 22.3) and the look of
    # real crops (turns=1: 14.3 -> 19.3), together. 2 epochs, every epoch kept; run the weights
    # with --set virtual_camera=true.
    [[ -d data/backgrounds ]] || bash scripts/natural_backgrounds.sh
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --backgrounds data/backgrounds --photometric-prob 0.5 --virtual-camera \
      --keep-epochs "$@" ;;
  ours-appearance-encoder-finetune)
    # ours-appearance-finetune with the XFeat encoder trained too, at a tenth of the rate
    # (--set freeze_encoder=false --encoder-lr-scale 0.1; the issue's "fine-tuned at a lower
    # rate"): whether descriptors adapted to objects over natural clutter score real crops better.
    [[ -d data/backgrounds ]] || bash scripts/natural_backgrounds.sh
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --set freeze_encoder=false --encoder-lr-scale 0.1 \
      --backgrounds data/backgrounds --photometric-prob 0.5 --keep-epochs "$@" ;;
  ours-appearance-wide-finetune)
    # ours-appearance-finetune with a wider positive region: the 8 sampled positives within 25
    # degrees of the ground truth instead of 15, the near negatives within 45 instead of 30 (the
    # objective's positive_deg and near_deg): a smoother score that real crops' noise may move
    # less, at the cost of a blunter peak (Acc@15).
    [[ -d data/backgrounds ]] || bash scripts/natural_backgrounds.sh
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --set positive_deg=25 --set near_deg=45 \
      --backgrounds data/backgrounds --photometric-prob 0.5 --keep-epochs "$@" ;;
  ours-mix-stage2)
    # Stage 2 of the shipped weights (ours-xfeat-each-curriculum, from the same stage 1) on the
    # furniture renders and GROP-Synth together (data/sh3d/mix-train.json from
    # scripts/furniture_renders.sh, validated on the same 51 GROP-Synth objects as every run:
    # --val-objects 51, where the default tenth would hold out 131, GROP-Synth's included), with
    # the look of real crops throughout (natural backgrounds, photometric 0.5): the whole stage on
    # real-world shapes, where ours-sh3d-finetune was 2 epochs from the shipped weights. Every
    # epoch kept. Runs stage 1 first when its weights are missing.
    [[ -f data/sh3d/mix-train.json ]] || bash scripts/furniture_renders.sh
    [[ -d data/backgrounds ]] || bash scripts/natural_backgrounds.sh
    [[ -f out/train/ours-xfeat-selfpairs-each/weights.pt ]] ||
      bash "$0" ours-xfeat-selfpairs-each "$@"
    "$grop" train --method ours --pairs data/sh3d/mix-train.json --out "out/train/$run" \
      "${stage2[@]}" --backgrounds data/backgrounds --photometric-prob 0.5 \
      --val-objects 51 --keep-epochs --init out/train/ours-xfeat-selfpairs-each/weights.pt "$@" ;;
  ours-fast4096-stage2)
    # Stage 2 of the shipped weights (ours-xfeat-each-curriculum, from the same stage 1 as the
    # other stage 2 reruns) with 16 times the hypotheses per pair, 4,096 instead of 256, scored by
    # the fast path with its own backward pass (train_scoring=fast; equal to the grid path up to
    # float rounding, 1.6 s a step at 4,096 where the grid path takes 0.93 s at 256). The one
    # lever of the issue's "cheaper steps": more of the InfoNCE's negatives, towards the paper's
    # 9,000. Every epoch kept. Runs stage 1 first when its weights are missing.
    [[ -f out/train/ours-xfeat-selfpairs-each/weights.pt ]] ||
      bash "$0" ours-xfeat-selfpairs-each "$@"
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" "${stage2[@]}" \
      --set train_hypotheses=4096 --set train_scoring=fast --keep-epochs \
      --init out/train/ours-xfeat-selfpairs-each/weights.pt "$@" ;;
  ours-appearance-occlude-finetune)
    # ours-appearance-finetune with occluders on half the views as well (--occlude-prob 0.5, as
    # ours-occlude): the two fine-tunes that each lifted the LM-O crops on their own.
    [[ -d data/backgrounds ]] || bash scripts/natural_backgrounds.sh
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --backgrounds data/backgrounds --photometric-prob 0.5 --occlude-prob 0.5 \
      --keep-epochs "$@" ;;
  ours-sh3d-finetune)
    # The shipped weights fine-tuned as ours-appearance-finetune (natural backgrounds, photometric
    # jitter) on renders of real-world object meshes instead of GROP-Synth's procedural ones: the
    # 798 readable models of Debian's sweethome3d-furniture, 12 views each by Zero123's camera
    # (scripts/furniture_renders.sh makes data/sh3d/train.json), validated on its last tenth of
    # objects. The closest to the paper's Objaverse that this machine has.
    [[ -f data/sh3d/train.json ]] || bash scripts/furniture_renders.sh
    [[ -d data/backgrounds ]] || bash scripts/natural_backgrounds.sh
    "$grop" train --method ours --pairs data/sh3d/train.json --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --backgrounds data/backgrounds --photometric-prob 0.5 --keep-epochs "$@" ;;
  ours-photo-finetune)
    # ours-appearance-finetune without the natural backgrounds (procedural noise behind half the
    # views, as the shipped weights): what the photometric part alone does.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" --epochs 2 \
      "${occlude[@]}" --photometric-prob 0.5 --keep-epochs "$@" ;;
  ours-vc-stage1)
    # ours-xfeat-selfpairs-each (the shipped weights' stage 1) with the ground truths between the
    # crops' virtual cameras (--virtual-camera), the start of ours-vc-stage2.
    "$grop" train --method ours --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 \
      --set near_deg=30 --set positive_samples=8 --set positive_loss=each \
      --set val_hypotheses=50000 --virtual-camera --max-hours 0.5 "$@" ;;
  ours-vc-stage2)
    # The shipped weights' whole curriculum in the virtual cameras' frame: stage 2's recipe
    # (ours-xfeat-each-curriculum) with --virtual-camera, from ours-vc-stage1, every epoch kept.
    # ours-vc-finetune showed the frame worth a few points on real LM-O but, as a fine-tune, cost
    # 3 points on held-out synthetic pairs (docs/experiments.md, "Real LM-O: resolution and
    # off-centre crops"); this measures the frame without the fine-tune. Run the weights with
    # --set virtual_camera=true.
    "$grop" train --method ours --pairs "$train" --out "out/train/$run" "${stage2[@]}" \
      --virtual-camera --keep-epochs --init out/train/ours-vc-stage1/weights.pt "$@" ;;
  ours-lmo-finetune)
    # The LINEMOD protocol's training (PROTOCOL.md): real crops of the LM-O training objects (ape,
    # can, eggbox, glue, holepuncher; cat, driller and duck are the unseen test objects), started
    # from the shipped GROP-Synth weights; half the queries turned, as the paper trains LINEMOD.
    # One object is held out for validation, which is not turned (as the lmo lists are not).
    "$grop" train --method ours --pairs data/lmo/lmo-train.json --out "out/train/$run" --epochs 4 \
      --steps-per-epoch 100 --batch 8 --lr 1e-4 --val-pairs 64 --val-objects 1 --inplane-prob 0.5 \
      "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 --set near_fraction=0.25 \
      --set near_deg=30 --set positive_samples=8 --set positive_loss=each \
      --set val_hypotheses=50000 --init methods/weights/ours-grop-synth/weights.pt "$@" ;;
  ours-lmo-render)
    # ours-lmo-finetune's recipe on renders of the same training objects (1,500 views near their
    # real poses, over the real frames) instead of their 24 real frames; holepuncher held out, its
    # queries not turned (as the lmo lists are not; the list itself is an objaverse one).
    "$grop" train --method ours --pairs data/lmo-render/train.json --out "out/train/$run" \
      --epochs 6 --steps-per-epoch 100 --batch 8 --lr 1e-4 --val-pairs 64 --val-objects 1 \
      --inplane-prob 0.5 --val-inplane off "${xfeat[@]}" "${ours[@]}" --set peer_fraction=0.25 \
      --set near_fraction=0.25 --set near_deg=30 --set positive_samples=8 \
      --set positive_loss=each --set val_hypotheses=50000 \
      --init methods/weights/ours-grop-synth/weights.pt "$@" ;;
  relpose-xfeat-selfpairs-each)
    # relpose's stage 1 as ours-xfeat-selfpairs-each (not yet run): self pairs, frozen XFeat, 8
    # positives sampled within 15 degrees, each held above the negatives. relpose has no
    # test-time turns, so its queries are turned over the whole circle (U(-180, 180)).
    "$grop" train --method relpose --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" --set positive_samples=8 --max-hours 0.5 "$@" ;;
  relpose-xfeat-selfpairs-gt)
    # The control: relpose-xfeat-selfpairs-each with RelPose's own objective (the exact ground
    # truth as the only positive, its negative log-softmax).
    "$grop" train --method relpose --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 2 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" --max-hours 0.5 "$@" ;;
  relpose-xfeat-selfpairs-hard)
    # relpose-xfeat-selfpairs-each with ours' hard negatives (a quarter within 30 degrees of the
    # ground truth, a quarter near the batch's other ground truths): the self pairs' ground truths
    # are all turns about the optical axis, which uniform negatives alone tell apart by the
    # rotation, without the images.
    "$grop" train --method relpose --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 4 --steps-per-epoch 100 --batch 8 --lr 3e-4 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" --set positive_samples=8 --set near_fraction=0.25 --set peer_fraction=0.25 \
      --set near_deg=30 --max-hours 0.5 "$@" ;;
  relpose-xfeat-each-curriculum)
    # relpose's stage 2 on ours' budget (12 x 250 steps of 8), --init from its stage 1 (not yet run).
    "$grop" train --method relpose --pairs "$train" --out "out/train/$run" --epochs 12 \
      --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs 128 --inplane-prob 1 "${xfeat[@]}" \
      --set positive_samples=8 --init out/train/relpose-xfeat-selfpairs-each/weights.pt "$@" ;;
  relpose-xfeat-hard-curriculum)
    # relpose on ours' budget and recipe (12 x 250 steps of 8 on the training family, every query
    # turned, frozen XFeat, 8 sampled positives, ours' hard negatives), started from its smallest
    # case relpose-xfeat-selfpairs-hard as ours started from ours-xfeat-selfpairs-each.
    "$grop" train --method relpose --pairs "$train" --out "out/train/$run" --epochs 12 \
      --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs 128 --inplane-prob 1 "${xfeat[@]}" \
      --set positive_samples=8 --set near_fraction=0.25 --set peer_fraction=0.25 \
      --set near_deg=30 --init out/train/relpose-xfeat-selfpairs-hard/weights.pt "$@" ;;
  regress-xfeat-3k)
    # regress on ours' budget (12 x 250 steps of 8 on the training family, every query turned,
    # frozen XFeat); regression has no hypotheses to sample.
    "$grop" train --method regress --pairs "$train" --out "out/train/$run" --epochs 12 \
      --steps-per-epoch 250 --batch 8 --lr 3e-4 --val-pairs 128 --inplane-prob 1 "${xfeat[@]}" \
      "$@" ;;
  relpose-xfeat-corr-selfpairs) relpose_cells_selfpairs correlation "$@" ;;
  regress-xfeat-corr-selfpairs) regress_cells_selfpairs correlation "$@" ;;
  relpose-xfeat-corr-curriculum) relpose_cells_curriculum correlation relpose-xfeat-corr-selfpairs "$@" ;;
  regress-xfeat-corr-curriculum) regress_cells_curriculum correlation regress-xfeat-corr-selfpairs "$@" ;;
  relpose-xfeat-match-selfpairs) relpose_cells_selfpairs matches "$@" ;;
  regress-xfeat-match-selfpairs) regress_cells_selfpairs matches "$@" ;;
  relpose-xfeat-match-curriculum) relpose_cells_curriculum matches relpose-xfeat-match-selfpairs "$@" ;;
  regress-xfeat-match-curriculum) regress_cells_curriculum matches regress-xfeat-match-selfpairs "$@" ;;
  regress-xfeat-match-45)
    # regress-xfeat-match-selfpairs with the queries turned by U(-45, 45) only: does the plain MLP
    # read a turn within XFeat's range? (validation still turns U(-180, 180))
    regress_cells_selfpairs matches --inplane-max-deg 45 "$@" ;;
  regress-xfeat-match-45-180)
    # ... then the whole circle, from its weights.
    regress_cells_selfpairs matches --init out/train/regress-xfeat-match-45/weights.pt "$@" ;;
  regress-xfeat-match-t05-lr1e3)
    # regress-xfeat-match-selfpairs with sharper matches and a higher rate.
    "$grop" train --method regress --pairs data/grop-synth/train-self.json --out "out/train/$run" \
      --epochs 4 --steps-per-epoch 100 --batch 8 --lr 1e-3 --val-pairs 64 --inplane-prob 1 \
      "${xfeat[@]}" --set pair_feature=matches --set match_temperature=0.05 --threads 1 "$@" ;;
  regress-xfeat-turns-selfpairs)
    # regress's smallest case with the head shared by the quarter-turn blocks (head=turns).
    regress_cells_selfpairs matches --set head=turns "$@" ;;
  regress-xfeat-turns-curriculum)
    # regress-xfeat-3k with head=turns on the correspondence field, from its smallest case.
    regress_cells_curriculum matches regress-xfeat-turns-selfpairs --set head=turns "$@" ;;
  regress-xfeat-turns-curriculum-val512)
    # regress-xfeat-turns-curriculum validated on 512 held-out pairs instead of 128 (the same
    # training: validation draws nothing from the training's streams), so that the best epoch is
    # chosen on less noise: on 128 pairs its epochs were within 24-29% (a few pairs).
    val_pairs=512 regress_cells_curriculum matches regress-xfeat-turns-selfpairs --set head=turns "$@" ;;
  regress-xfeat-turns16-selfpairs)
    # regress-xfeat-turns-selfpairs on 16 x 16 cells (XFeat's 32 x 32 pooled 2 x 2, not 4 x 4):
    # a finer field for a finer turn. (c3d=16 only keeps the unused 3D backbone's sizes
    # consistent, dim = c3d x feature_size.)
    regress_cells_selfpairs matches --set head=turns --set feature_size=16 --set c3d=16 "$@" ;;
  regress-xfeat-turns16-curriculum)
    val_pairs=512 regress_cells_curriculum matches regress-xfeat-turns16-selfpairs --set head=turns \
      --set feature_size=16 --set c3d=16 "$@" ;;
  relpose-xfeat-match16-selfpairs)
    # relpose-xfeat-match-selfpairs on 16 x 16 cells, the lever that worked for regress.
    relpose_cells_selfpairs matches --set feature_size=16 --set c3d=16 "$@" ;;
  relpose-xfeat-match16-curriculum)
    # Its stage 2 on the training family: stage 1's Acc@30 (76.6 against 75.0 on 8 x 8) measured
    # the turn's reading, not its precision, which is what the in-plane sanity list's Acc@15 asks
    # of relpose (regress's 16 x 16 cells took its sanity mini Acc@15 from 80.5 to 87.9).
    val_pairs=512 relpose_cells_curriculum matches relpose-xfeat-match16-selfpairs \
      --set feature_size=16 --set c3d=16 "$@" ;;
  relpose-xfeat-match-pd5-selfpairs | relpose-xfeat-match-pd7-selfpairs)
    # relpose-xfeat-match-selfpairs with the positives drawn within 5 (7.5) degrees of the ground
    # truth instead of 15: every positive is held above the negatives, so the energy is flat over
    # the positives' ball and its argmax lands anywhere in it (median error 11.7 degrees on the
    # held-out objects' in-plane pairs, that of a uniform draw in a 15-degree ball: 11.9).
    pd=5; [[ $run == *pd7* ]] && pd=7.5
    relpose_cells_selfpairs matches --set positive_deg=$pd "$@" ;;
  relpose-xfeat-match-pd5-curriculum | relpose-xfeat-match-pd7-curriculum)
    pd=5; [[ $run == *pd7* ]] && pd=7.5
    val_pairs=512 relpose_cells_curriculum matches "${run%-curriculum}-selfpairs" \
      --set positive_deg=$pd "$@" ;;
  relpose-xfeat-match-stage3 | relpose-xfeat-match-stage3-lr1e4)
    # A short third stage on self pairs at a tenth of stage 1's rate, from stage 2's best weights
    # (relpose-xfeat-match-curriculum): stage 2 on the family costs the in-plane precision that
    # stage 1 had (the in-plane sanity list: Acc@15 87.4 on the whole list); does a little of
    # stage 1's data bring it back without losing the family's Acc@30? (-lr1e4: 4 epochs at a
    # third of stage 1's rate, after 2 at 3e-5 moved nothing; shipped.)
    epochs=2 lr=3e-5
    [[ $run == *lr1e4 ]] && epochs=4 lr=1e-4
    epochs=$epochs lr=$lr relpose_cells_selfpairs matches \
      --init out/train/relpose-xfeat-match-curriculum/weights.pt "$@" ;;
  regress-xfeat)
    "$grop" train --method regress --pairs "$train" --out "out/train/$run" "${common[@]}" \
      "${xfeat[@]}" --threads 1 --max-hours 1.0 "$@" ;;
  relpose-xfeat)
    "$grop" train --method relpose --pairs "$train" --out "out/train/$run" "${common[@]}" \
      "${xfeat[@]}" --threads 1 --max-hours 1.0 "$@" ;;
  *) echo "unknown run $run" >&2; exit 2 ;;
esac
