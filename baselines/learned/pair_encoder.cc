#include "baselines/learned/pair_encoder.h"

#include <stdexcept>
#include <string>

namespace grop::baselines {

int PairEncoderConfig::FeatureDim() const {
  const int s = backbone.feature_size / volume_pool;
  if (encoder == "xfeat")
    return 2 * kXFeatAdapterChannels * (backbone.feature_size / 2) * (backbone.feature_size / 2);
  return encoder == "cnn" ? 2 * backbone.enc_channels : 2 * backbone.c3d_out * s * s * s;
}

void PairEncoderConfig::Check() const {
  if (encoder != "cnn" && encoder != "ours" && encoder != "xfeat")
    throw std::invalid_argument("encoder must be cnn, ours or xfeat");
  backbone.Check();
  if (encoder == "xfeat" && backbone.encoder != "xfeat")
    throw std::invalid_argument("encoder xfeat needs the backbone's encoder to be xfeat");
  if (encoder == "xfeat" && backbone.feature_size % 2)
    throw std::invalid_argument("encoder xfeat needs an even feature_size");
  if (volume_pool < 1 || backbone.feature_size % volume_pool != 0)
    throw std::invalid_argument("volume_pool must be a positive divisor of feature_size (" +
                                std::to_string(backbone.feature_size) + ")");
}

Json PairEncoderConfig::ToJson() const {
  return {{"encoder", encoder}, {"volume_pool", volume_pool}, {"backbone", backbone.ToJson()}};
}

PairEncoderConfig PairEncoderConfig::FromJson(const Json& j) {
  PairEncoderConfig c;
  if (j.contains("encoder")) c.encoder = j.at("encoder").get<std::string>();
  if (j.contains("volume_pool")) c.volume_pool = j.at("volume_pool").get<int>();
  if (j.contains("backbone")) c.backbone = ours::OursConfig::FromJson(j.at("backbone"));
  // encoder xfeat is the backbone's image encoder with XFeat's weights: implied, not a second
  // setting to keep in step.
  if (c.encoder == "xfeat") c.backbone.encoder = "xfeat";
  c.Check();
  return c;
}

PairEncoderImpl::PairEncoderImpl(const PairEncoderConfig& c) : config(c) {
  c.Check();
  if (c.encoder == "cnn" || c.encoder == "xfeat") {
    cnn = register_module("cnn", ours::CnnEncoder(c.backbone));
    if (c.encoder == "xfeat")
      adapter = register_module(
          "adapter",
          torch::nn::Sequential(torch::nn::Conv2d(torch::nn::Conv2dOptions(c.backbone.enc_channels,
                                                                           kXFeatAdapterChannels, 3)
                                                      .stride(2)
                                                      .padding(1)),
                                torch::nn::ReLU()));
  } else {
    ours::OursConfig b = c.backbone;
    backbone = register_module("backbone", ours::OursNet(b));
  }
}

torch::Tensor PairEncoderImpl::forward(const torch::Tensor& ref, const torch::Tensor& qry) {
  const int64_t b = ref.size(0);
  if (adapter) {
    // XFeat's cells keep their layout: a learned stride-2 conv, then flattened (global pooling
    // of frozen, nearly rotation-covariant descriptors would discard the rotation).
    const torch::Tensor f = adapter->forward(cnn(torch::cat({ref, qry}, 0))).flatten(1);
    return torch::cat({f.slice(0, 0, b), f.slice(0, b, 2 * b)}, 1);
  }
  if (cnn) {
    // Both views in one batch through the shared encoder, then global average pooling.
    const torch::Tensor f = cnn(torch::cat({ref, qry}, 0)).mean({2, 3});  // [2B, C]
    return torch::cat({f.slice(0, 0, b), f.slice(0, b, 2 * b)}, 1);
  }
  auto [vr, vq] = backbone->Volumes(ref, qry, is_training());
  if (config.volume_pool > 1) {
    vr = torch::avg_pool3d(vr, config.volume_pool);
    vq = torch::avg_pool3d(vq, config.volume_pool);
  }
  return torch::cat({vr.flatten(1), vq.flatten(1)}, 1);
}

std::vector<torch::Tensor> PairEncoderImpl::EncoderParameters() {
  return cnn ? cnn->parameters() : backbone->encoder->parameters();
}

std::vector<torch::Tensor> PairEncoderImpl::OtherParameters() {
  std::vector<torch::Tensor> out;
  if (adapter) return adapter->parameters();
  if (!backbone) return out;
  for (const auto& p : backbone->named_parameters())
    // The aggregation module of the backbone takes no part here (no gradient, left out).
    if (p.key().rfind("encoder.", 0) != 0 && p.key().rfind("agg", 0) != 0) out.push_back(p.value());
  return out;
}

}  // namespace grop::baselines
