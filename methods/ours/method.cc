#include "methods/ours/method.h"

#include <filesystem>
#include <thread>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/learn/tensor.h"
#include "grop/random.h"
#include "methods/ours/fast_verify.h"

#ifndef GROP_SOURCE_DIR
#define GROP_SOURCE_DIR "."
#endif

namespace grop::ours {

namespace fs = std::filesystem;

std::string DefaultWeightsPath() {
  return std::string(GROP_SOURCE_DIR) + "/methods/weights/ours-grop-synth/weights.pt";
}

namespace {

// Scores [B, M] of per-sample hypotheses rots [B, M, 3, 3].
torch::Tensor BatchScores(OursNet& net, const torch::Tensor& vr, const torch::Tensor& vq,
                          const torch::Tensor& rots) {
  const int64_t b = rots.size(0), m = rots.size(1);
  const torch::Tensor eq = net->Embed(vq);  // [B, ...]
  torch::Tensor rotated =
      net->Rotate(vr.unsqueeze(1)
                      .expand({b, m, -1, -1, -1, -1})
                      .reshape({b * m, vr.size(1), vr.size(2), vr.size(3), vr.size(4)}),
                  rots.reshape({b * m, 3, 3}));
  torch::Tensor er = net->Embed(rotated);
  er = er.view({b, m, er.size(1), -1});
  return (er * eq.view({b, 1, eq.size(1), -1})).sum(2).mean(2);
}

class OursMethod : public Method {
 public:
  explicit OursMethod(const Options& o)
      : hypotheses_(o.Int("hypotheses")),
        seed_(static_cast<uint64_t>(o.Int("seed"))),
        chunk_(o.Int("chunk")),
        search_(o.String("search")) {
    const fs::path weights =
        o.String("weights").empty() ? DefaultWeightsPath() : o.String("weights");
    const fs::path config = weights.parent_path() / "config.json";
    if (!fs::exists(weights))
      throw UsageError("ours: no weights at " + weights.string() +
                       "; train them with `grop train --method ours` (README) or pass "
                       "--set weights=PATH");
    if (!fs::exists(config)) throw UsageError("ours: no config.json beside " + weights.string());
    JsonIn in(config.string());
    const Json cfg = in.Parse(ReadFile(config));
    config_ = OursConfig::FromJson(in.Get(cfg, "model", "").at("net"));
    net_ = OursNet(config_);
    learn::LoadWeights(*net_, weights);
    net_->eval();
    // Debian's LibTorch starts with one intra-op thread; the method is internally parallel, so it
    // takes every core unless told otherwise.
    learn::SetTorchThreads(
        o.Int("threads") > 0 ? static_cast<int>(o.Int("threads"))
                             : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
    if (search_ == "fibonacci")
      fixed_ = learn::RotationsToTensor(SuperFibonacciRotations(hypotheses_));
  }

  Prediction Predict(const PairInput& pair) override {
    torch::NoGradGuard ng;
    const torch::Tensor ref =
        learn::CropToTensor(pair.reference.crop, config_.input_size).unsqueeze(0);
    const torch::Tensor qry = learn::CropToTensor(pair.query.crop, config_.input_size).unsqueeze(0);
    auto [vr, vq] = net_->Volumes(ref, qry, false);
    std::vector<Mat3> hyps;
    torch::Tensor rots = fixed_;
    if (search_ == "random") {
      Rng rng(seed_, "ours/hypotheses/" + pair.pair_id);
      hyps = RandomRotations(static_cast<int>(hypotheses_), rng);
      rots = learn::RotationsToTensor(hyps);
    }
    // The fast path (precomputed first aggregation layer) whenever the model has the module.
    const torch::Tensor s = FastVerifier::Supports(config_) ? FastVerifier(net_, vq, vr).Score(rots)
                                                            : net_->Score(vq, vr, rots, chunk_);
    const int64_t best = s.argmax().item<int64_t>();
    Prediction p;
    p.R = learn::TensorToRotation(rots[best]);
    p.score = s[best].item<double>();
    return p;
  }

 private:
  int64_t hypotheses_;
  uint64_t seed_;
  int64_t chunk_;
  std::string search_;
  OursConfig config_;
  OursNet net_{nullptr};
  torch::Tensor fixed_;
};

}  // namespace

MethodInfo OursMethodInfo() {
  MethodInfo info;
  info.name = "ours";
  info.description =
      "3D-aware hypothesis and verification (Zhao et al., ICLR 2024): verifier scores random "
      "rotation hypotheses by rotating a learned 3D volume; argmax";
  info.options = {
      OptionSpec::String("weights", "", "weights file (config.json beside it); empty: shipped"),
      OptionSpec::Int("hypotheses", 50000, "rotation hypotheses per pair (paper: 50,000)", 1,
                      10000000),
      OptionSpec::String("search", "random",
                         "random: uniform hypotheses seeded by the pair id; fibonacci: one "
                         "equivolumetric set",
                         {"random", "fibonacci"}),
      OptionSpec::Int("seed", 0, "seed of the hypotheses", 0, 1e15),
      OptionSpec::Int("chunk", 2048, "hypotheses scored at once (memory vs. speed)", 1, 1e7),
      OptionSpec::Int("threads", 0, "LibTorch threads (0: every core)", 0, 1024)};
  info.internally_parallel = true;
  return info;
}

std::unique_ptr<Method> CreateOursMethod(const Options& options) {
  return std::make_unique<OursMethod>(options);
}

torch::Tensor InfoNce(const torch::Tensor& scores, const torch::Tensor& positive,
                      double temperature, const torch::Tensor& weights) {
  const torch::Tensor s = scores / temperature;
  const torch::Tensor log_pos = torch::logsumexp(s.masked_fill(~positive, -1e9), 1);
  const torch::Tensor loss = -(log_pos - torch::logsumexp(s, 1));
  return (loss * weights).sum() / weights.sum().clamp_min(1.0);
}

OursLearned::OursLearned(const OursConfig& model, const OursTrainConfig& train)
    : config_(model), train_(train), net_(model) {}

std::vector<torch::Tensor> OursLearned::EncoderParameters() {
  return net_->encoder->parameters();
}

std::vector<torch::Tensor> OursLearned::OtherParameters() {
  std::vector<torch::Tensor> out;
  for (const auto& p : net_->named_parameters())
    if (p.key().rfind("encoder.", 0) != 0) out.push_back(p.value());
  return out;
}

torch::Tensor OursLearned::Loss(const learn::Batch& batch) {
  const int64_t b = batch.ref.size(0), m = train_.train_hypotheses;
  auto [vr, vq] = net_->Volumes(batch.ref, batch.qry, true);
  // Hypotheses: the ground truth first, then uniform random rotations.
  std::vector<Mat3> hyps;
  hyps.reserve(b * m);
  std::vector<float> keep(b, 1.0f);
  for (int64_t i = 0; i < b; ++i) {
    const Mat3 gt = learn::TensorToRotation(batch.R_gt[i]);
    if (DegFromRad(RotationAngle(gt)) >= train_.max_gt_deg) keep[i] = 0;
    Rng rng(train_.seed, "ours/train/" + std::to_string(step_) + "/" + batch.pair_ids[i]);
    hyps.push_back(gt);
    for (int64_t k = 1; k < m; ++k) hyps.push_back(RandomRotation(rng));
  }
  ++step_;
  const torch::Tensor rots = learn::RotationsToTensor(hyps).view({b, m, 3, 3});
  const torch::Tensor gt = batch.R_gt.unsqueeze(1);
  // Geodesic distance to the ground truth: positives within positive_deg.
  const torch::Tensor tr = (rots.transpose(2, 3).matmul(gt)).diagonal(0, 2, 3).sum(-1);
  const torch::Tensor ang = torch::acos(((tr - 1) / 2).clamp(-1, 1)) * (180.0 / M_PI);
  const torch::Tensor pos = ang < train_.positive_deg;
  return InfoNce(BatchScores(net_, vr, vq, rots), pos, train_.temperature, torch::tensor(keep));
}

std::vector<Mat3> OursLearned::Predict(const learn::Batch& batch) {
  auto [vr, vq] = net_->Volumes(batch.ref, batch.qry, false);
  std::vector<Mat3> out;
  for (int64_t i = 0; i < batch.ref.size(0); ++i) {
    Rng rng(train_.seed, "ours/val/" + batch.pair_ids[i]);
    const torch::Tensor rots =
        learn::RotationsToTensor(RandomRotations(train_.val_hypotheses, rng));
    const torch::Tensor s = net_->Score(vq.slice(0, i, i + 1), vr.slice(0, i, i + 1), rots);
    out.push_back(learn::TensorToRotation(rots[s.argmax().item<int64_t>()]));
  }
  return out;
}

Json OursLearned::Config() const {
  return {{"method", "ours"},
          {"net", config_.ToJson()},
          {"objective",
           {{"train_hypotheses", train_.train_hypotheses},
            {"val_hypotheses", train_.val_hypotheses},
            {"temperature", train_.temperature},
            {"positive_deg", train_.positive_deg},
            {"max_gt_deg", train_.max_gt_deg},
            {"seed", train_.seed}}}};
}

}  // namespace grop::ours
