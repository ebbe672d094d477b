// Fuzzes the config.json beside a learned method's weights: learn::LocateWeights (grop/learn/
// trainer.h: finds it, reads "model", checks "model.method") and the configuration readers the
// methods run on its "model" before building a network: ours::OursConfig::FromJson on "net"
// with OursTrainConfig::FromJson on "objective" (methods/ours), RelPoseConfig::FromJson and
// RegressConfig::FromJson (baselines/learned, through PairEncoderConfig::FromJson). The bytes are
// written as config.json beside an empty weights.pt; the three method names are tried in turn.
//
// The methods catch any std::exception of FromJson and report it as "config.json: model: ..."
// (FormatError), so here too any std::exception of FromJson is accepted; crashes, leaks and
// undefined behaviour are not.
#include <cmath>

#include "baselines/learned/regress.h"
#include "baselines/learned/relpose.h"
#include "fuzz_util.h"
#include "grop/files.h"
#include "grop/learn/trainer.h"
#include "methods/ours/method.h"
#include "methods/ours/model.h"

using namespace grop;
namespace fs = std::filesystem;

namespace {

// KNOWN BUGS, reported and not fixed here (methods/ and baselines/ belong to other work): the
// FromJson readers take integer fields with nlohmann's get<int>() / get<uint64_t>(), which is
// undefined behaviour for a float outside the type's range (1e10, or -1.5 for a uint64_t seed)
// and truncates integers beyond 32 bits; and OursConfig::Check multiplies c3d * feature_size in
// int, which overflows for large sizes. Inputs that would only find these again are skipped
// (GROP_FUZZ_KNOWN_BUGS=1 in the environment runs them: tests/fuzz/corpus/weights_config/
// known-bug-* reproduce each); delete this filter once the readers check their ranges.
bool HitsKnownBug(const Json& j) {
  static const char* const kIntegerKeys[] = {"input_size",
                                             "feature_size",
                                             "enc_channels",
                                             "dim",
                                             "heads",
                                             "blocks",
                                             "ffn_mult",
                                             "c3d",
                                             "c3d_out",
                                             "agg_dim",
                                             "turns",
                                             "train_hypotheses",
                                             "val_hypotheses",
                                             "positive_samples",
                                             "mine_hypotheses",
                                             "volume_pool",
                                             "embed_dim",
                                             "freqs",
                                             "layers",
                                             "train_queries",
                                             "val_rotations",
                                             "hidden",
                                             "seed"};
  if (j.is_array()) {
    for (const Json& v : j)
      if (HitsKnownBug(v)) return true;
    return false;
  }
  if (!j.is_object()) return false;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const Json& v = it.value();
    if (HitsKnownBug(v)) return true;
    if (!v.is_number()) continue;
    bool integer_key = false;
    for (const char* k : kIntegerKeys) integer_key |= it.key() == k;
    if (!integer_key) continue;
    const double d = v.get<double>();
    if (it.key() == "seed") {
      if (v.is_number_float() && !(d > -1.0 && d < 18446744073709551616.0)) return true;
    } else if (v.is_number_float() && !(d > -2147483649.0 && d < 2147483648.0)) {
      return true;
    }
    if ((it.key() == "c3d" || it.key() == "feature_size") && std::abs(d) > 32767) return true;
  }
  return false;
}

const fs::path& WeightsPath() {
  static const fs::path p = [] {
    const fs::path w = fuzz::TempDir() / "weights.pt";
    WriteFileAtomic(w, "");
    return w;
  }();
  return p;
}

template <typename F>
void Config(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    // What the user reads after "config.json: model: ".
    if (std::string(e.what()).empty()) fuzz::Bug("a configuration error without a message");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fs::path& weights = WeightsPath();
  WriteFileAtomic(weights.parent_path() / "config.json",
                  std::string(reinterpret_cast<const char*>(data), size));
  for (const char* method : {"ours", "relpose", "regress"}) {
    learn::TrainedWeights w;
    if (!fuzz::ExpectOnly([&] { w = learn::LocateWeights(method, weights.string(), ""); },
                          "config.json"))
      continue;
    static const bool known_bugs = std::getenv("GROP_FUZZ_KNOWN_BUGS") != nullptr;
    if (!known_bugs && HitsKnownBug(w.model)) return 0;
    const std::string m = method;
    if (m == "ours") {
      // As methods/ours/method.cc reads them (model.at("net"), then the objective for training).
      Config([&] { (void)ours::OursConfig::FromJson(w.model.at("net")); });
      Config([&] { (void)ours::OursTrainConfig::FromJson(w.model.at("objective")); });
    } else if (m == "relpose") {
      Config([&] { (void)baselines::RelPoseConfig::FromJson(w.model); });
    } else {
      Config([&] { (void)baselines::RegressConfig::FromJson(w.model); });
    }
  }
  return 0;
}
