// The config.json beside a learned method's weights (written by learn::Train, trainer.h): found
// and its "model" read without LibTorch, so that what reads only the configuration (the methods'
// FromJson readers, tests/fuzz/fuzz_weights_config) needs no network code.
#pragma once

#include <filesystem>
#include <string>

#include "grop/json_fields.h"

namespace grop::learn {

// The weights a learned method runs with and the model configuration stored beside them
// (config.json's "model", written by Train). `weights` empty means `default_path` (the shipped
// weights); errors name the method and say how to get weights.
struct TrainedWeights {
  std::filesystem::path weights;
  Json model;
};
TrainedWeights LocateWeights(const std::string& method, const std::string& weights,
                             const std::string& default_path);

}  // namespace grop::learn
