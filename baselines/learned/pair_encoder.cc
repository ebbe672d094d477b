#include "baselines/learned/pair_encoder.h"

namespace grop::baselines {

namespace F = torch::nn::functional;

PairEncoderImpl::PairEncoderImpl(const PairEncoderConfig& c) : config(c) {
  c.Check();
  if (c.encoder == "cnn" || c.encoder == "xfeat") {
    cnn = register_module("cnn", ours::CnnEncoder(c.backbone));
    if (c.encoder == "xfeat" && c.pair_feature == "concat")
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
  if (config.pair_feature != "concat") {
    // The reference and the query turned by ours::TurnDeg(k, t) (ours::TurnQueries: quarter
    // turns are exact permutations of the pixels), all through the encoder in one batch; each
    // cell's descriptor L2-normalised.
    const int t = config.corr_turns;
    const torch::Tensor f =
        F::normalize(cnn(torch::cat({ref, ours::TurnQueries(qry, t)}, 0)).flatten(2),
                     F::NormalizeFuncOptions().dim(1));  // [(1+t)B, C, F*F]
    const torch::Tensor fr = f.slice(0, 0, b);
    const torch::Tensor fq = f.slice(0, b).view({t, b, f.size(1), f.size(2)});
    // c[b, k, i, j] = <reference cell i, turned query k's cell j>, in [-1, 1].
    const torch::Tensor c = torch::einsum("bci,kbcj->bkij", {fr, fq});  // [B, t, N, N]
    if (config.pair_feature == "correlation") return c.flatten(1);
    // "matches": each reference cell's expected match position (x, y in [-1, 1], the cell
    // centres' mean under softmax_j(c / temperature)) and its best cosine: [B, t, N, 3].
    const int64_t n = config.backbone.feature_size;
    const torch::Tensor centres = (torch::arange(n, c.options()) + 0.5) * (2.0 / n) - 1.0;
    const torch::Tensor grid =
        torch::stack({centres.repeat({n}), centres.repeat_interleave(n)}, 1);  // [N, 2]: x, y
    const torch::Tensor p = torch::softmax(c / config.match_temperature, -1);
    return torch::cat({torch::matmul(p, grid), std::get<0>(c.max(-1, true))}, -1).flatten(1);
  }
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
