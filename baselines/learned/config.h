// The configurations of the learned baselines (RelPose, regression; relpose.h, regress.h) and of
// their shared pair encoder (pair_encoder.h), as config.json's "model" holds them: read
// (FromJson: unknown keys, wrong types and integers beyond their field's type are errors that
// name the key), checked and written without LibTorch.
#pragma once

#include <cstdint>
#include <string>

#include "grop/json_fields.h"
#include "grop/learn/hypotheses.h"
#include "methods/ours/config.h"

namespace grop::baselines {

inline constexpr int kXFeatAdapterChannels = 128;

struct PairEncoderConfig {
  std::string encoder = "cnn";  // "cnn", "ours" or "xfeat"
  ours::OursConfig backbone;    // sizes of the shared backbone (ours' defaults)
  int volume_pool = 2;          // encoder "ours": average pooling of each volume (divides S)
  // How the two views' features become one vector (pair_encoder.h): "concat" (RelPose's: each
  // view's feature, side by side) or "correlation" (the cosine of every reference cell with every
  // query cell, encoders "cnn" and "xfeat"), over the query turned by corr_turns quarter turns
  // (1, 2 or 4: k * 360 / corr_turns degrees, k = 0 .. corr_turns - 1; exact on the pixel grid).
  // "matches" turns the cosines into a correspondence field: for each reference cell and turn,
  // the expected position of its match (softmax over the query cells at match_temperature) and
  // its best cosine.
  std::string pair_feature = "concat";
  int corr_turns = 4;
  double match_temperature = 0.1;

  int FeatureDim() const;  // length of the pair feature vector
  void Check() const;      // throws std::invalid_argument naming the field
  Json ToJson() const;
  // Reads {"encoder", "volume_pool", "pair_feature", "corr_turns", "match_temperature",
  // "backbone"} keys of `j` (other keys are the caller's).
  static PairEncoderConfig FromJson(const Json& j);
  // Whether `key` of a "net" object is one of FromJson's (the caller reads the others).
  static bool Reads(const std::string& key) {
    return key == "encoder" || key == "volume_pool" || key == "pair_feature" ||
           key == "corr_turns" || key == "match_temperature" || key == "backbone";
  }
};

struct RegressConfig {
  PairEncoderConfig pair;
  int hidden = 256;
  // "mlp" (default; the paper's: one MLP on the whole pair feature) or "turns" (pair features
  // correlation or matches only): one MLP shared by the corr_turns blocks, each block's 6D turned
  // back by its turn and the blocks blended by a softmax of the MLP's seventh output (regress.h).
  std::string head = "mlp";

  void Check() const;
  Json ToJson() const;  // {"method", "net"}
  static RegressConfig FromJson(const Json& j);
};

// The largest `freqs` of RelPose's rotation encoding (RelPoseConfig::Check says why).
inline constexpr int kMaxFreqs = 32;

struct RelPoseConfig {
  PairEncoderConfig pair;
  int embed_dim = 256;       // E
  int freqs = 8;             // L: frequencies 2^0 .. 2^7 (144 numbers for 9 entries)
  int layers = 2;            // hidden E -> E layers of the energy MLP
  int train_queries = 4096;  // rotations per pair in training, the ground truth included
  int val_rotations = 4096;  // grid for validation accuracy in training
  uint64_t seed = 0;         // of the training queries
  // Sampled positives (default 0: the exact ground truth as query 0 and the negative log-softmax
  // of its score, RelPose's objective). With k > 0 a pair's first k queries are rotations drawn
  // within positive_deg of its ground truth (RotationsNear) and the loss holds each of them
  // above the negatives (ours::InfoNce with each_positive, temperature 1: the mean over the
  // positives of -log(e^p / (e^p + sum over the negatives))); shared queries within positive_deg
  // count as positives too. The fix that made `ours` learn (README, "Making the learned methods
  // learn"): with the exact ground truth as the only positive an energy can peak far more
  // narrowly than the inference grid's spacing.
  int positive_samples = 0;
  double positive_deg = 15.0;
  // Negatives near the ground truth and near the batch's other ground truths (default 0: uniform
  // only, RelPose's objective), as `ours` draws them (grop/learn/hypotheses.h): shares of the
  // train_queries - 1 after the ground truth, drawn per pair before the shared uniform ones.
  // Those within positive_deg of the ground truth count as positives with positive_samples > 0.
  double near_fraction = 0.0;
  double near_deg = 45.0;
  double peer_fraction = 0.0;

  learn::HypothesisDraw Draw() const {
    return {positive_samples, positive_deg, near_fraction, near_deg, peer_fraction};
  }
  void Check() const;
  Json ToJson() const;                           // {"method", "net", "objective"}
  static RelPoseConfig FromJson(const Json& j);  // the object ToJson writes
};

}  // namespace grop::baselines
