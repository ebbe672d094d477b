// The config.json beside a learned method's weights (written by learn::Train, trainer.h): found
// and its "model" read without LibTorch, so that what reads only the configuration (the methods'
// FromJson readers, tests/fuzz/fuzz_weights_config) needs no network code.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "grop/json_fields.h"

namespace grop::learn {

// The weights a learned method runs with and the model configuration stored beside them
// (config.json's "model", written by Train). `weights` empty means `default_path` (the shipped
// weights); errors name the method and say how to get weights.
struct TrainedWeights {
  std::filesystem::path weights;
  Json model;
  // The frame of the ground truths they learned: config.json's data.virtual_camera (`grop train
  // --virtual-camera`: between the crops' virtual cameras; grop/virtual_camera.h), false when
  // absent (every run before that option).
  bool virtual_camera = false;
};
TrainedWeights LocateWeights(const std::string& method, const std::string& weights,
                             const std::string& default_path);

// Weights trained between the crops' virtual cameras answer in that frame, so their method must
// run with `virtual_camera=true`; without it every answer would be off by the crops' virtual
// cameras, silently. That is a UsageError naming the weights and the option to set. The other
// way is allowed: weights trained on the cameras' rotations read through the virtual cameras are
// the README's measurement of the correction alone ("Off-centre crops").
void CheckWeightsFrame(const std::string& method, const TrainedWeights& w, bool virtual_camera);

// The weights file a run reads: `weights` (the method's weights option) or, when that is empty,
// `default_path`. LocateWeights and every MethodInfo::input_files go through it, so that the file
// a provenance records is the file the method loads.
inline std::string WeightsFileOf(const std::string& weights, const std::string& default_path) {
  return weights.empty() ? default_path : weights;
}

// A learned method's input files (MethodInfo::input_files, recorded by sha256 in a run's
// provenance): the weights file and the config.json beside it, whose model sizes shape the
// results as much as the weights do.
inline std::vector<std::pair<std::string, std::string>> WeightsInputFiles(
    const std::string& weights, const std::string& default_path) {
  const std::filesystem::path w = WeightsFileOf(weights, default_path);
  return {{"weights", w.string()}, {"config", (w.parent_path() / "config.json").string()}};
}

}  // namespace grop::learn
