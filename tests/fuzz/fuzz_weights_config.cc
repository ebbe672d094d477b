// Fuzzes the config.json beside a learned method's weights: learn::LocateWeights (grop/learn/
// weights_file.h: finds it, reads "model", checks "model.method") and the configuration readers the
// methods run on its "model" before building a network: ours::OursConfig::FromJson on "net"
// with OursTrainConfig::FromJson on "objective" (methods/ours/config.h), RelPoseConfig::FromJson
// and RegressConfig::FromJson (baselines/learned/config.h, through PairEncoderConfig::FromJson).
// The bytes are written as config.json beside an empty weights.pt; the three method names are
// tried in turn. No LibTorch: the readers are in grop_learned_config.
//
// The methods catch any std::exception of FromJson and report it as "config.json: model: ..."
// (FormatError). The readers' own error is std::invalid_argument naming the key; any other
// exception (e.g. nlohmann's bare "[json.exception.type_error.302] ..." for a wrong type) is a
// bug here, as are crashes, leaks, undefined behaviour (an integer cast out of range, an
// overflowing size product) and a configuration that reads differently once written back.
#include "baselines/learned/config.h"
#include "fuzz_util.h"
#include "grop/files.h"
#include "grop/learn/weights_file.h"
#include "methods/ours/config.h"

using namespace grop;
namespace fs = std::filesystem;

namespace {

const fs::path& WeightsPath() {
  static const fs::path p = [] {
    const fs::path w = fuzz::TempDir() / "weights.pt";
    WriteFileAtomic(w, "");
    return w;
  }();
  return p;
}

// Reads `j` with T::FromJson; what it accepts must read back the same from its ToJson.
template <typename T>
void Config(const Json& j) {
  try {
    const Json written = T::FromJson(j).ToJson();
    if (T::FromJson(written).ToJson() != written)
      fuzz::Bug("a configuration that reads back differently: " + written.dump());
  } catch (const std::invalid_argument& e) {
    // What the user reads after "config.json: model: ".
    fuzz::CheckMessage("std::invalid_argument", e.what(), {});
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
    const std::string m = method;
    if (m == "ours") {
      // As methods/ours/method.cc reads "net" (its absence is the method's own error, naming
      // model.net), then the objective for training.
      if (const auto net = w.model.find("net"); net != w.model.end())
        Config<ours::OursConfig>(*net);
      if (const auto obj = w.model.find("objective"); obj != w.model.end())
        Config<ours::OursTrainConfig>(*obj);
    } else if (m == "relpose") {
      Config<baselines::RelPoseConfig>(w.model);
    } else {
      Config<baselines::RegressConfig>(w.model);
    }
  }
  return 0;
}
