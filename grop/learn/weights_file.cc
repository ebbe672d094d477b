#include "grop/learn/weights_file.h"

#include "grop/error.h"
#include "grop/files.h"

namespace grop::learn {

namespace fs = std::filesystem;

TrainedWeights LocateWeights(const std::string& method, const std::string& weights,
                             const std::string& default_path) {
  TrainedWeights t;
  t.weights = WeightsFileOf(weights, default_path);
  if (!fs::exists(t.weights))
    throw UsageError(method + ": no weights at " + t.weights.string() +
                     "; train them with `grop train --method " + method +
                     "` (README) or pass --set weights=PATH");
  const fs::path config = t.weights.parent_path() / "config.json";
  if (!fs::exists(config))
    throw UsageError(method + ": no config.json beside " + t.weights.string());
  JsonIn in(config.string());
  const Json cfg = in.Parse(ReadFile(config));
  t.model = in.Object(in.Get(cfg, "model", ""), "model");
  const std::string trained = in.String(in.Get(t.model, "method", "model"), "model.method");
  if (trained != method)
    in.Fail("model.method", "weights of " + Quoted(trained) + ", not of " + Quoted(method));
  if (const Json* data = in.Find(cfg, "data", ""))
    if (const Json* vc = in.Find(in.Object(*data, "data"), "virtual_camera", "data")) {
      if (!vc->is_boolean()) in.Fail("data.virtual_camera", "expected true or false");
      t.virtual_camera = vc->get<bool>();
    }
  return t;
}

void CheckWeightsFrame(const std::string& method, const TrainedWeights& w, bool virtual_camera) {
  if (!w.virtual_camera || virtual_camera) return;
  throw UsageError(method + ": the weights at " + w.weights.string() +
                   " were trained between the crops' virtual cameras (grop train "
                   "--virtual-camera): run them with --set virtual_camera=true");
}

}  // namespace grop::learn
