#include "grop/builtin_methods.h"

#include "baselines/register.h"
#include "grop/error.h"
#include "grop/exec_method.h"
#include "grop/trivial_methods.h"
#if GROP_TORCH_METHODS
#include "baselines/learned/regress.h"
#include "baselines/learned/relpose.h"
#include "baselines/xfeat_matching.h"
#include "grop/learn/trainer.h"
#include "methods/ours/method.h"
#endif

namespace grop {

void RegisterBuiltinMethods(MethodRegistry& registry) {
  RegisterTrivialMethods(registry);  // identity, random
  RegisterExecMethod(registry);      // exec: external-process plugins
  for (auto& [info, factory] : baselines::FeatureMatchingMethods())  // sparse, dense, inplane
    registry.Register(std::move(info), std::move(factory));
#if GROP_TORCH_METHODS  // grop/CMakeLists.txt: the methods below run on LibTorch
  // The feature-matching baselines on pretrained networks (XFeat, LighterGlue; nets/).
  registry.Register(baselines::XFeatLgMethodInfo(),
                    [](const Options& o) -> std::unique_ptr<Method> {
                      return std::make_unique<baselines::XFeatMatchMethod>(o, "lighterglue");
                    });
  registry.Register(baselines::XFeatDenseMethodInfo(),
                    [](const Options& o) -> std::unique_ptr<Method> {
                      return std::make_unique<baselines::XFeatMatchMethod>(o, "dense");
                    });
  // ours; head=energy is the paper's RelPose* ablation: RelPose's energy head on the 3D-aware
  // backbone, i.e. `relpose` weights trained with encoder=ours, run through the relpose method.
  registry.Register(ours::OursMethodInfo(), [](const Options& o) -> std::unique_ptr<Method> {
    if (o.String("head") != "energy") return ours::CreateOursMethod(o);
    const std::string given = learn::WeightsPath("ours", o);
    const std::string weights = given.empty() ? baselines::RelPoseStarDefaultWeightsPath() : given;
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
    return baselines::CreateRelPoseMethod(r);
  });
  registry.Register(baselines::RelPoseMethodInfo(), baselines::CreateRelPoseMethod);
  registry.Register(baselines::RegressMethodInfo(), baselines::CreateRegressMethod);
#endif
}

}  // namespace grop
