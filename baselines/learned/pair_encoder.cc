#include "baselines/learned/pair_encoder.h"

namespace grop::baselines {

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
