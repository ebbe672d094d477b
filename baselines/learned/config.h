// The configurations of the learned baselines (RelPose, regression; relpose.h, regress.h) and of
// their shared pair encoder (pair_encoder.h), as config.json's "model" holds them: read
// (FromJson: unknown keys, wrong types and integers beyond their field's type are errors that
// name the key), checked and written without LibTorch.
#pragma once

#include <cstdint>
#include <string>

#include "grop/json_fields.h"
#include "methods/ours/config.h"

namespace grop::baselines {

inline constexpr int kXFeatAdapterChannels = 128;

struct PairEncoderConfig {
  std::string encoder = "cnn";  // "cnn", "ours" or "xfeat"
  ours::OursConfig backbone;    // sizes of the shared backbone (ours' defaults)
  int volume_pool = 2;          // encoder "ours": average pooling of each volume (divides S)

  int FeatureDim() const;  // length of the pair feature vector
  void Check() const;      // throws std::invalid_argument naming the field
  Json ToJson() const;
  // Reads {"encoder", "volume_pool", "backbone"} keys of `j` (other keys are the caller's).
  static PairEncoderConfig FromJson(const Json& j);
  // Whether `key` of a "net" object is one of FromJson's (the caller reads the others).
  static bool Reads(const std::string& key) {
    return key == "encoder" || key == "volume_pool" || key == "backbone";
  }
};

struct RegressConfig {
  PairEncoderConfig pair;
  int hidden = 256;

  void Check() const;
  Json ToJson() const;  // {"method", "net"}
  static RegressConfig FromJson(const Json& j);
};

struct RelPoseConfig {
  PairEncoderConfig pair;
  int embed_dim = 256;       // E
  int freqs = 8;             // L: frequencies 2^0 .. 2^7 (144 numbers for 9 entries)
  int layers = 2;            // hidden E -> E layers of the energy MLP
  int train_queries = 4096;  // rotations per pair in training, the ground truth included
  int val_rotations = 4096;  // grid for validation accuracy in training
  uint64_t seed = 0;         // of the training queries

  void Check() const;
  Json ToJson() const;                           // {"method", "net", "objective"}
  static RelPoseConfig FromJson(const Json& j);  // the object ToJson writes
};

}  // namespace grop::baselines
