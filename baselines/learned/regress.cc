#include "baselines/learned/regress.h"

#include <tuple>

#include "baselines/learned/turn_back.h"
#include "grop/error.h"
#include "grop/learn/tensor.h"
#include "grop/learn/weights_file.h"
#include "grop/virtual_camera.h"
#include "methods/ours/model.h"

#ifndef GROP_SOURCE_DIR
#define GROP_SOURCE_DIR "."
#endif

namespace grop::baselines {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

torch::Tensor Rotation6D(const torch::Tensor& x) {
  const auto opts = F::NormalizeFuncOptions().dim(1).eps(1e-8);
  const torch::Tensor a1 = x.slice(1, 0, 3), a2 = x.slice(1, 3, 6);
  const torch::Tensor b1 = F::normalize(a1, opts);
  const torch::Tensor b2 = F::normalize(a2 - (b1 * a2).sum(1, true) * b1, opts);
  const torch::Tensor b3 = torch::cross(b1, b2, 1);
  return torch::stack({b1, b2, b3}, 2);  // columns b1, b2, b3
}

torch::Tensor GeodesicLoss(const torch::Tensor& pred, const torch::Tensor& gt) {
  const torch::Tensor tr = pred.transpose(1, 2).matmul(gt).diagonal(0, 1, 2).sum(-1);
  return torch::acos(((tr - 1) / 2).clamp(-1 + 1e-6, 1 - 1e-6)).mean();
}

RegressNetImpl::RegressNetImpl(const RegressConfig& c) : config(c) {
  c.Check();
  encoder = register_module("encoder", PairEncoder(c.pair));
  const bool turns = c.head == "turns";
  const int in = turns ? c.pair.FeatureDim() / c.pair.corr_turns : c.pair.FeatureDim();
  head = register_module("head", nn::Sequential(nn::Linear(in, c.hidden), nn::LeakyReLU(),
                                                nn::Linear(c.hidden, c.hidden), nn::LeakyReLU(),
                                                nn::Linear(c.hidden, turns ? 7 : 6)));
  if (turns) {
    // RotZ(-theta_k) for each block: [t, 3, 3].
    std::vector<Mat3> undo;
    for (int k = 0; k < c.pair.corr_turns; ++k)
      undo.push_back(ours::TurnRotation(k, c.pair.corr_turns).transpose());
    undo_turn = learn::RotationsToTensor(undo);  // a constant, not a weight: not registered
  }
}

torch::Tensor RegressNetImpl::forward(const torch::Tensor& ref, const torch::Tensor& qry) {
  const torch::Tensor f = encoder(ref, qry);
  if (config.head != "turns") return Rotation6D(head->forward(f));
  const int64_t b = f.size(0), t = config.pair.corr_turns;
  const torch::Tensor out = head->forward(f.view({b * t, -1})).view({b, t, 7});
  const torch::Tensor r_k = Rotation6D(out.slice(2, 0, 6).reshape({b * t, 6})).view({b, t, 3, 3});
  // Candidates RotZ(-theta_k) R_k, then the weighted mean of their first two columns.
  const torch::Tensor cand = torch::matmul(undo_turn.to(r_k.dtype()).unsqueeze(0), r_k);
  const torch::Tensor w = torch::softmax(out.select(2, 6), 1).view({b, t, 1, 1});
  const torch::Tensor mean = (w * cand).sum(1);  // [B, 3, 3]
  return Rotation6D(torch::cat({mean.select(2, 0), mean.select(2, 1)}, 1));
}

torch::Tensor RegressLearned::Loss(const learn::Batch& batch) {
  return GeodesicLoss(net_->forward(batch.ref, batch.qry), batch.R_gt);
}

std::vector<Mat3> RegressLearned::Predict(const learn::Batch& batch) {
  const torch::Tensor r = net_->forward(batch.ref, batch.qry);
  std::vector<Mat3> out;
  for (int64_t i = 0; i < r.size(0); ++i) out.push_back(learn::TensorToRotation(r[i]));
  return out;
}

std::string RegressDefaultWeightsPath() {
  return std::string(GROP_SOURCE_DIR "/methods/weights/regress-grop-synth/weights.pt");
}

namespace {

class RegressMethod : public Method {
 public:
  explicit RegressMethod(const Options& o)
      : turn_back_(TurnBackOptions::Read(o)), virtual_camera_(o.Bool("virtual_camera")) {
    std::tie(config_, net_) = LoadTrained<RegressNet, RegressConfig>(
        "regress", learn::WeightsPath("regress", o), RegressDefaultWeightsPath(), o.Int("threads"),
        virtual_camera_);
  }

  Prediction Predict(const PairInput& pair) override {
    torch::NoGradGuard ng;
    const int s = config_.pair.backbone.input_size;
    const torch::Tensor ref = learn::CropToTensor(pair.reference.crop, s).unsqueeze(0);
    const auto answer = [&](const cv::Mat& query_crop) {
      const torch::Tensor r = net_->forward(ref, learn::CropToTensor(query_crop, s).unsqueeze(0));
      // Gram-Schmidt in float32: re-orthonormalised in double so the result passes IsRotation.
      return NearestRotation(learn::TensorToRotation(r[0]));
    };
    Prediction p;
    p.R = RefineByTurningBack(pair.query.crop, answer(pair.query.crop), turn_back_, answer);
    if (virtual_camera_) p.R = CameraFromCrops(p.R, pair);
    return p;
  }

 private:
  TurnBackOptions turn_back_;
  bool virtual_camera_;  // grop/virtual_camera.h
  RegressConfig config_;
  RegressNet net_{nullptr};
};

}  // namespace

MethodInfo RegressMethodInfo() {
  MethodInfo info;
  info.name = "regress";
  info.description =
      "Direct regression of the 6D rotation representation from the pair's features (the "
      "paper's Regress baseline)";
  // turn_back 1: on the held-out training objects' in-plane pairs Acc@15 88.7 -> 92.0, on their
  // family pairs Acc@30 unchanged (README, "Test-time turn-back"). Spread 20 (relpose's, not
  // tuned again): in-plane Acc@15 92.0 -> 96.7 (38 pairs gained, 9 lost), family (1,086 pairs)
  // Acc@30 30.9 -> 31.2 (8 gained, 5 lost), Acc@15 20.5 -> 22.0. 4 forward passes a pair, not 2.
  info.options = {learn::WeightsOptionSpec(), learn::CheckpointOptionSpec()};
  for (const OptionSpec& spec : TurnBackOptions{1, 20.0, 3}.Specs()) info.options.push_back(spec);
  info.options.push_back(VirtualCameraOptionSpec());
  info.options.push_back(learn::ThreadsOptionSpec());
  info.input_files = [](const Options& o) {
    return learn::WeightsInputFiles(learn::WeightsPath("regress", o), RegressDefaultWeightsPath());
  };
  info.internally_parallel = true;
  return info;
}

std::unique_ptr<Method> CreateRegressMethod(const Options& options) {
  return std::make_unique<RegressMethod>(options);
}

}  // namespace grop::baselines
