// The configuration of the 3D-aware method (`ours`): the network's sizes and options (model.h
// builds it) and the training objective (method.h), as config.json's "model" holds them: read
// (FromJson: unknown keys, wrong types and integers beyond their field's type are errors that
// name the key), checked and written without LibTorch.
#pragma once

#include <cstdint>
#include <string>

#include "grop/json_fields.h"
#include "grop/learn/hypotheses.h"

namespace grop::ours {

struct OursConfig {
  // The image encoder: "cnn" (CnnEncoder's CNN, trained from scratch) or "xfeat" (the pretrained
  // XFeat backbone of nets/xfeat.h with its published weights: its 64-channel descriptor map at
  // 1/8 of input_size, average-pooled to feature_size and L2-normalised per cell; needs
  // enc_channels = 64 and input_size a multiple of 32 with input_size / 8 a power-of-2 multiple
  // of feature_size, e.g. 256 -> 32 x 32 cells -> 8 x 8).
  std::string encoder = "cnn";
  bool freeze_encoder = false;  // encoder weights fixed (no gradient through it)
  int input_size = 128;         // encoder input side, px (crops are resized to it; paper: 256)
  int feature_size = 8;         // H_f = W_f = D_f of the feature map and volume
  int enc_channels = 256;       // encoder output channels (paper: 768 from MiDaS DPT)
  int dim = 256;                // token dimension C = c3d * feature_size
  int heads = 4;                // attention heads (dim / heads per head; paper: 4 x 64)
  int blocks = 4;               // 3D reasoning blocks
  int ffn_mult = 2;             // GEGLU hidden size = ffn_mult * dim
  int c3d = 32;                 // C3d after the reshape
  int c3d_out = 16;             // channels after the 3D residual block
  int agg_dim = 32;             // C2d of the aggregation module
  bool attention = true;        // ablation "without attention layers": false
  bool aggregation = true;      // ablation "without aggregation": cosine on the raw volumes
  std::string mask = "3d";      // "3d" (paper), "2d" (mask RGB patches), "none"
  double mask_ratio = 0.25;     // fraction of voxels (or 2D patches) zeroed
  double mask_prob = 0.5;       // fraction of training samples that are masked
  // Test-time in-plane turns (inference and validation, not the training loss): the query is
  // also verified turned about the crop's centre by 360 k / turns degrees, k < turns, each turn's
  // best hypothesis composed back (R = RotZ(theta_k)^T R'_k) and the best-scoring turn kept, so
  // that the verifier only has to cover in-plane turns of +-180 / turns degrees (a model trained
  // with `grop train --inplane-max-deg 45` and turns = 4). 1: the query as it is (the paper).
  int turns = 1;

  void Check() const;  // throws std::invalid_argument with the field
  Json ToJson() const;
  static OursConfig FromJson(const Json& j);  // unknown keys are an error
};

struct OursTrainConfig {
  int train_hypotheses = 1024;  // per pair (paper: 9,000; fewer for CPU training)
  int val_hypotheses = 4096;    // per pair for validation accuracy
  double temperature = 0.1;
  double positive_deg = 15.0;
  double max_gt_deg = 90.0;
  // Hard negatives, an option beside the paper (default off): this share of a pair's training
  // hypotheses (after the ground truth) is drawn within near_deg of the ground truth
  // (RotationsNear), the rest uniformly. With few hypotheses per pair (256 here against the
  // paper's 9,000) uniform negatives are nearly all far from the identity while the ground
  // truths are within max_gt_deg of it, which an identity prior can exploit (README, "Learned
  // methods"); negatives near the ground truth take that shortcut away. Those within
  // positive_deg count as positives, as any hypothesis does.
  double near_fraction = 0.0;
  double near_deg = 45.0;
  // Negatives from the ground truths' own distribution (default off): this share of a pair's
  // hypotheses is drawn within near_deg of the ground truth of another pair of the batch, so
  // that a prior over rotations (the ground truths sit near the identity: view pairs under 90
  // degrees) no longer separates the ground truth from its negatives; only the images do.
  double peer_fraction = 0.0;
  // Sampled positives instead of the exact ground truth (default 0: the ground truth itself, as
  // the shipped weights were trained). With k > 0 the first k hypotheses are rotations drawn
  // within positive_deg of the ground truth (RotationsNear) and the ground truth itself is not
  // among them, as with the paper's 9,000 uniform hypotheses (about 8.5 fall within 15 degrees).
  // The exact ground truth as the one positive lets a verifier score a delta at the ground truth
  // that no finite search set hits; sampled positives ask for a peak as wide as positive_deg.
  int positive_samples = 0;
  // Mined hard negatives (default 0): this share of a pair's hypotheses are the highest-scoring
  // of `mine_hypotheses` uniform rotations farther than positive_deg from the ground truth, scored
  // by the current model (the fast verifier, no gradient) on the step's own volumes. These are the
  // rotations the search would answer wrongly with (inference scores 50,000 hypotheses; an
  // InfoNCE over 256 uniform ones never meets them).
  double mined_fraction = 0.0;
  int mine_hypotheses = 4096;
  // The loss over the positives: "any" (paper Eq. 6: the positives' summed probability, which
  // one high positive satisfies; with the exact ground truth among them the verifier can score a
  // peak far narrower than any search's spacing) or "each" (InfoNce's each_positive: every
  // positive above the negatives, so the score must be high over all of positive_deg; use with
  // positive_samples).
  std::string positive_loss = "any";
  // How a training step scores its hypotheses: "grid" (the paper's path: every reference volume
  // rotated by affine grid + trilinear grid sample, then aggregated; the shipped weights were
  // trained so) or "fast" (FastTrainScores: the first aggregation conv applied before the
  // rotation, with its own backward pass; equal up to float rounding, several times cheaper per
  // hypothesis, so that thousands of hypotheses per pair fit a CPU step). "fast" needs the
  // aggregation module (not the aggregation=false ablation).
  std::string train_scoring = "grid";
  uint64_t seed = 0;
  // The sampling fields as the draw shared with relpose (grop/learn/hypotheses.h).
  learn::HypothesisDraw Draw() const {
    return {positive_samples, positive_deg, near_fraction, near_deg, peer_fraction};
  }
  Json ToJson() const;
  static OursTrainConfig FromJson(const Json& j);  // throws std::invalid_argument
};

// config.json's "model" for `ours`: {"method": "ours", "net": ..., "objective": ...}.
Json OursModelJson(const OursConfig& net, const OursTrainConfig& objective);

}  // namespace grop::ours
