#include "app/torch_methods.h"

#include "baselines/learned/regress.h"
#include "baselines/learned/relpose.h"
#include "baselines/xfeat_matching.h"
#include "baselines/zsp.h"
#include "grop/error.h"
#include "grop/learn/trainer.h"
#include "grop/learn/weights_file.h"
#include "methods/ours/method.h"

namespace grop {

std::vector<std::pair<MethodInfo, MethodFactory>> TorchMethods() {
  std::vector<std::pair<MethodInfo, MethodFactory>> out;
  // The feature-matching baselines on pretrained networks (XFeat, LighterGlue; nets/).
  out.emplace_back(baselines::XFeatLgMethodInfo(), [](const Options& o) -> std::unique_ptr<Method> {
    return std::make_unique<baselines::XFeatMatchMethod>(o, "lighterglue");
  });
  out.emplace_back(baselines::XFeatDenseMethodInfo(),
                   [](const Options& o) -> std::unique_ptr<Method> {
                     return std::make_unique<baselines::XFeatMatchMethod>(o, "dense");
                   });
  // ZSP (zero-shot, needs depth) on XFeat's dense descriptors.
  out.emplace_back(baselines::ZspMethodInfo(), baselines::CreateZspMethod);
  // ours; head=energy is the paper's RelPose* ablation: RelPose's energy head on the 3D-aware
  // backbone, i.e. `relpose` weights trained with encoder=ours, run through the relpose method.
  MethodInfo ours_info = ours::OursMethodInfo();
  // The weights file each head reads (below) and its config.json, so that the provenance records
  // their sha256.
  ours_info.input_files = [](const Options& o) {
    return learn::WeightsInputFiles(learn::WeightsPath("ours", o),
                                    o.String("head") == "energy"
                                        ? baselines::RelPoseStarDefaultWeightsPath()
                                        : ours::VariantWeightsPath(o));
  };
  out.emplace_back(std::move(ours_info), [](const Options& o) -> std::unique_ptr<Method> {
    if (o.String("head") != "energy") return ours::CreateOursMethod(o);
    const std::string weights = learn::WeightsFileOf(learn::WeightsPath("ours", o),
                                                     baselines::RelPoseStarDefaultWeightsPath());
    // RelPose* is relpose on the 3D-aware backbone: weights of plain RelPose (encoder=cnn) would
    // run another model under this name.
    const learn::TrainedWeights w = learn::LocateWeights("relpose", weights, weights);
    // Read as relpose itself reads it (baselines::LoadTrained), so that a malformed config.json
    // is an error naming the file and field, not a JSON type error.
    std::string encoder;
    try {
      encoder = baselines::RelPoseConfig::FromJson(w.model).pair.encoder;
    } catch (const std::exception& e) {
      throw FormatError((w.weights.parent_path() / "config.json").string(), "model", e.what());
    }
    if (encoder != "ours")
      throw UsageError(
          "ours: head=energy (RelPose*) needs relpose weights trained with "
          "encoder=ours; " +
          w.weights.string() + " has encoder=" + encoder);
    Options r("relpose", baselines::RelPoseMethodInfo().options);
    r.Set("weights", weights);
    r.Set("threads", o.Int("threads"));
    r.Set("virtual_camera", o.Bool("virtual_camera"));
    return baselines::CreateRelPoseMethod(r);
  });
  out.emplace_back(baselines::RelPoseMethodInfo(), baselines::CreateRelPoseMethod);
  out.emplace_back(baselines::RegressMethodInfo(), baselines::CreateRegressMethod);
  return out;
}

void RegisterTorchMethods(MethodRegistry& registry) {
  for (auto& [info, factory] : TorchMethods())
    registry.Register(std::move(info), std::move(factory));
}

}  // namespace grop
