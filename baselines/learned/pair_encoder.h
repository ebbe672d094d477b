// The image-pair encoder shared by the learned baselines (RelPose, regression), so that they see
// the same crops and can use the same backbone as the 3D-aware method (issue 9, PROTOCOL.md):
//
//   encoder = "cnn":  each crop through the 3D-aware method's CNN encoder (ours::CnnEncoder, the
//                     same sizes: input_size, feature_size, enc_channels), global average pooled
//                     to enc_channels numbers (RelPose pools ResNet-50 to 2048 the same way);
//                     the two vectors concatenated: [B, 2 * enc_channels].
//   encoder = "ours": the whole 3D-aware backbone (encoder, lifting, self/cross attention, 3D
//                     volume; ours::OursNet::Volumes), both volumes average-pooled over
//                     volume_pool^3 voxels, flattened and concatenated:
//                     [B, 2 * c3d_out * (feature_size / volume_pool)^3]. With the energy head
//                     this is the paper's "RelPose*" ablation (same backbone, energy-based head).
//                     volume_pool = 2 (default) gives 2,048 numbers, the size of RelPose's pooled
//                     ResNet-50 feature, and keeps RelPose*'s first layer at 0.5 M parameters
//                     (unpooled: 16,384 inputs, 4.2 M, which took the weights over 20 MB).
//   encoder = "xfeat": each crop through the pretrained XFeat (the backbone's image encoder with
//                     encoder xfeat, ours/model.h: 64 channels pooled to feature_size), then a
//                     learned 3x3 stride-2 conv to kXFeatAdapterChannels and ReLU, flattened
//                     (8 x 8 cells: 128 x 4 x 4 = 2,048 per view, RelPose's feature size again):
//                     [B, 2 * 128 * (feature_size / 2)^2]. Not globally pooled: XFeat's frozen
//                     descriptors barely change under a rotation of the image, their layout does.
//
// That is pair_feature "concat" (default; RelPose's: the views' features side by side, to be
// compared by the head). pair_feature "correlation" (encoders "cnn" and "xfeat") gives the head
// the comparison itself: each view's F x F cells (F = feature_size), each cell's descriptor
// L2-normalised, and the cosine of every reference cell with every query cell, for the query as
// given and turned back by each quarter turn (corr_turns = 4; 2: half turns; 1: as given):
// [B, corr_turns * F^2 * F^2] (16,384 for F = 8). Why: on the budget here the concatenated
// features' heads did not learn even an in-plane turn (README, "Making the learned methods
// learn"), while the cosines of the cells are a correspondence map from which a turn is a
// pattern to read. XFeat's descriptors follow a turn of about +-45 degrees only (the reason for
// `ours`'s turns), so one of the four quarter-turned queries is always within their range.
// pair_feature "matches" condenses each reference cell's row of cosines into a correspondence
// field: the expected position of its match (the query cells' centres, x and y in [-1, 1],
// weighted by softmax(cosine / match_temperature)) and its best cosine: [B, corr_turns * F^2 * 3]
// (768 for F = 8). Measured on self pairs turned U(-180, 180) (README): on the raw cosines
// neither head learnt in 400 steps; on the field `relpose` did (validation 14 -> 75%).
#pragma once

#include <torch/torch.h>

#include <string>

#include "baselines/learned/config.h"
#include "grop/error.h"
#include "grop/json_fields.h"
#include "grop/learn/trainer.h"
#include "methods/ours/model.h"

namespace grop::baselines {

struct PairEncoderImpl : torch::nn::Module {
  explicit PairEncoderImpl(const PairEncoderConfig& c);
  // Normalised crops [B, 3, S, S] of both views (learn/tensor.h) to [B, FeatureDim()].
  torch::Tensor forward(const torch::Tensor& ref, const torch::Tensor& qry);
  std::vector<torch::Tensor> EncoderParameters();  // trained at the encoder's lower rate
  std::vector<torch::Tensor> OtherParameters();

  PairEncoderConfig config;
  ours::CnnEncoder cnn{nullptr};
  torch::nn::Sequential adapter{nullptr};  // encoder "xfeat"
  ours::OursNet backbone{nullptr};
};
TORCH_MODULE(PairEncoder);

// The training-stack plumbing of a baseline built on a PairEncoder (RelPose, regression): `Net`
// is a module holder with an `encoder` member; `Config` has ToJson().
template <typename Net, typename Cfg>
class PairLearned : public learn::LearnedModel {
 public:
  explicit PairLearned(const Cfg& c) : config_(c), net_(c) {}
  torch::nn::Module& module() override { return *net_; }
  std::vector<torch::Tensor> EncoderParameters() override {
    return net_->encoder->EncoderParameters();
  }
  std::vector<torch::Tensor> OtherParameters() override {
    std::vector<torch::Tensor> p = net_->encoder->OtherParameters();
    for (const auto& q : net_->named_parameters())
      if (q.key().rfind("encoder.", 0) != 0) p.push_back(q.value());
    return p;
  }
  Json Config() const override { return config_.ToJson(); }
  Json ReadBack(const Json& config) const override { return Cfg::FromJson(config).ToJson(); }
  int InputSize() const override { return config_.pair.backbone.input_size; }
  Net& net() { return net_; }

 protected:
  Cfg config_;
  Net net_;
};

// A trained baseline for inference: the configuration from config.json beside the weights
// (learn::LocateWeights; `weights` empty = `default_path`), the network in eval mode, and the
// method's LibTorch threads set, after the method's `virtual_camera` option is checked against the
// weights' frame (learn::CheckWeightsFrame). Errors name the file and the field.
template <typename Net, typename Config>
std::pair<Config, Net> LoadTrained(const std::string& method, const std::string& weights,
                                   const std::string& default_path, int64_t threads,
                                   bool virtual_camera) {
  const learn::TrainedWeights w = learn::LocateWeights(method, weights, default_path);
  learn::CheckWeightsFrame(method, w, virtual_camera);
  Config c;
  try {
    c = Config::FromJson(w.model);
  } catch (const std::exception& e) {
    throw FormatError((w.weights.parent_path() / "config.json").string(), "model", e.what());
  }
  Net net(c);
  learn::LoadWeights(*net, w.weights);
  net->eval();
  learn::SetMethodThreads(threads);
  return {c, net};
}

}  // namespace grop::baselines
