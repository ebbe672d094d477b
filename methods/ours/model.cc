#include "methods/ours/model.h"

#include <cmath>

namespace grop::ours {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

torch::Tensor TurnQueries(const torch::Tensor& qry, int turns) {
  std::vector<torch::Tensor> out;
  for (int t = 0; t < turns; ++t) {
    const double deg = TurnDeg(t, turns), q = deg / 90.0;
    if (q == std::round(q)) {
      // Clockwise on screen is torch.rot90 from the W axis towards the H axis.
      out.push_back(torch::rot90(qry, static_cast<int64_t>(q) % 4, {3, 2}).contiguous());
      continue;
    }
    // affine_grid maps output to input coordinates: the inverse turn, RotZ(-theta) in (x, y);
    // normalised coordinates of a square tensor are isotropic.
    const double th = deg * M_PI / 180.0, c = std::cos(th), s = std::sin(th);
    const torch::Tensor theta = torch::tensor({c, s, 0.0, -s, c, 0.0}, qry.options())
                                    .view({1, 2, 3})
                                    .expand({qry.size(0), 2, 3});
    const torch::Tensor grid =
        F::affine_grid(theta, {qry.size(0), qry.size(1), qry.size(2), qry.size(3)}, false);
    // Sampled with the crop's own padding value outside: normalised crops (learn/tensor.h) map
    // the zero padding to -1.
    out.push_back(F::grid_sample(qry + 1.0, grid,
                                 F::GridSampleFuncOptions()
                                     .mode(torch::kBilinear)
                                     .padding_mode(torch::kZeros)
                                     .align_corners(false)) -
                  1.0);
  }
  return torch::cat(out, 0);
}

torch::Tensor SineCosinePositionalEncoding(int dim, int h, int w) {
  // Half the channels encode x, half y; within each half, sin and cos at geometric frequencies.
  torch::Tensor pe = torch::zeros({dim, h, w});
  const int quarter = dim / 4;
  auto ys = torch::arange(h, torch::kFloat32).view({h, 1}).expand({h, w});
  auto xs = torch::arange(w, torch::kFloat32).view({1, w}).expand({h, w});
  for (int i = 0; i < quarter; ++i) {
    const double f = std::pow(10000.0, -static_cast<double>(i) / quarter);
    pe[4 * i + 0] = torch::sin(xs * f);
    pe[4 * i + 1] = torch::cos(xs * f);
    pe[4 * i + 2] = torch::sin(ys * f);
    pe[4 * i + 3] = torch::cos(ys * f);
  }
  return pe.unsqueeze(0);
}

CnnEncoderImpl::CnnEncoderImpl(const OursConfig& c) : frozen(c.freeze_encoder) {
  if (c.encoder == "xfeat") {
    xfeat = register_module("xfeat", nets::LoadXFeat());
    xfeat_pool = c.input_size / 8 / c.feature_size;
    for (auto& p : xfeat->parameters()) p.set_requires_grad(!frozen);
    return;
  }
  body = nn::Sequential();
  int in = 3, ch = 32;
  for (int size = c.input_size; size > c.feature_size; size /= 2) {
    const int out = size / 2 == c.feature_size ? c.enc_channels : std::min(ch, c.enc_channels);
    body->push_back(nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(2).padding(1).bias(false)));
    body->push_back(nn::BatchNorm2d(out));
    body->push_back(nn::ReLU(true));
    body->push_back(nn::Conv2d(nn::Conv2dOptions(out, out, 3).padding(1).bias(false)));
    body->push_back(nn::BatchNorm2d(out));
    body->push_back(nn::ReLU(true));
    in = out;
    ch *= 2;
  }
  register_module("body", body);
}

torch::Tensor CnnEncoderImpl::forward(torch::Tensor x) {
  if (!xfeat) {
    if (frozen) {
      torch::NoGradGuard no_grad;
      return body->forward(x);
    }
    return body->forward(x);
  }
  torch::Tensor d;
  if (frozen) {
    torch::NoGradGuard no_grad;
    d = xfeat->Descriptors(x);
  } else {
    d = xfeat->Descriptors(x);
  }
  if (xfeat_pool > 1) d = F::avg_pool2d(d, F::AvgPool2dFuncOptions(xfeat_pool));
  return F::normalize(d, F::NormalizeFuncOptions().dim(1)) * 8.0;
}

AttentionLayerImpl::AttentionLayerImpl(int dim, int h, int ffn_mult) : heads(h) {
  q = register_module("q", nn::Linear(nn::LinearOptions(dim, dim).bias(false)));
  k = register_module("k", nn::Linear(nn::LinearOptions(dim, dim).bias(false)));
  v = register_module("v", nn::Linear(nn::LinearOptions(dim, dim).bias(false)));
  merge = register_module("merge", nn::Linear(nn::LinearOptions(dim, dim).bias(false)));
  ffn_in = register_module("ffn_in", nn::Linear(nn::LinearOptions(2 * dim, 2 * ffn_mult * dim)));
  ffn_out = register_module("ffn_out", nn::Linear(nn::LinearOptions(ffn_mult * dim, dim)));
  norm1 = register_module("norm1", nn::LayerNorm(nn::LayerNormOptions({dim})));
  norm2 = register_module("norm2", nn::LayerNorm(nn::LayerNormOptions({dim})));
}

torch::Tensor AttentionLayerImpl::forward(const torch::Tensor& x, const torch::Tensor& src) {
  const int64_t b = x.size(0), n = x.size(1), c = x.size(2), m = src.size(1), d = c / heads;
  auto split = [&](const torch::Tensor& t, int64_t len) {
    return t.view({b, len, heads, d}).transpose(1, 2);  // [B, heads, len, d]
  };
  const torch::Tensor qh = split(q(x), n), kh = split(k(src), m), vh = split(v(src), m);
  const torch::Tensor attn =
      torch::softmax(qh.matmul(kh.transpose(-1, -2)) / std::sqrt(double(d)), -1);
  torch::Tensor msg = attn.matmul(vh).transpose(1, 2).reshape({b, n, c});
  msg = norm1(merge(msg));
  auto gates = ffn_in(torch::cat({x, msg}, -1)).chunk(2, -1);  // GEGLU (Shazeer, 2020)
  msg = norm2(ffn_out(gates[0] * F::gelu(gates[1])));
  return x + msg;
}

OursNetImpl::OursNetImpl(const OursConfig& c) : config(c) {
  c.Check();
  encoder = register_module("encoder", CnnEncoder(c));
  lift = register_module("lift", learn::PointwiseConv2d(c.enc_channels, c.dim));
  res2d_a = register_module("res2d_a",
                            nn::Conv2d(nn::Conv2dOptions(c.dim, c.dim, 3).padding(1).bias(false)));
  res2d_bn_a = register_module("res2d_bn_a", nn::BatchNorm2d(c.dim));
  res2d_b = register_module("res2d_b",
                            nn::Conv2d(nn::Conv2dOptions(c.dim, c.dim, 3).padding(1).bias(false)));
  res2d_bn_b = register_module("res2d_bn_b", nn::BatchNorm2d(c.dim));
  if (c.attention) {
    for (int i = 0; i < c.blocks; ++i) {
      self_q->push_back(AttentionLayer(c.dim, c.heads, c.ffn_mult));
      self_r->push_back(AttentionLayer(c.dim, c.heads, c.ffn_mult));
      cross_q->push_back(AttentionLayer(c.dim, c.heads, c.ffn_mult));
      cross_r->push_back(AttentionLayer(c.dim, c.heads, c.ffn_mult));
    }
  }
  register_module("self_q", self_q);
  register_module("self_r", self_r);
  register_module("cross_q", cross_q);
  register_module("cross_r", cross_r);
  res3d_a = register_module(
      "res3d_a", nn::Conv3d(nn::Conv3dOptions(c.c3d, c.c3d_out, 3).padding(1).bias(false)));
  res3d_bn_a = register_module("res3d_bn_a", nn::BatchNorm3d(c.c3d_out));
  res3d_b = register_module(
      "res3d_b", nn::Conv3d(nn::Conv3dOptions(c.c3d_out, c.c3d_out, 3).padding(1).bias(false)));
  res3d_bn_b = register_module("res3d_bn_b", nn::BatchNorm3d(c.c3d_out));
  res3d_skip = register_module("res3d_skip", learn::PointwiseConv3d(c.c3d, c.c3d_out));
  const int planes = 3 * c.c3d_out * c.feature_size;
  agg1 = register_module("agg1", learn::PointwiseConv2d(planes, c.agg_dim));
  agg2 = register_module("agg2", learn::PointwiseConv2d(c.agg_dim, c.agg_dim));
  pos_enc = register_buffer("pos_enc",
                            SineCosinePositionalEncoding(c.dim, c.feature_size, c.feature_size));
}

namespace {
// Zeroes a `ratio` fraction of the cells of a [B, 1, cells...] mask on a `prob` fraction of the
// samples.
torch::Tensor RandomMask(std::vector<int64_t> shape, double ratio, double prob) {
  torch::Tensor keep = (torch::rand(shape) >= ratio).to(torch::kFloat32);
  torch::Tensor use = (torch::rand({shape[0]}) < prob).to(torch::kFloat32);
  for (size_t i = 1; i < shape.size(); ++i) use = use.unsqueeze(-1);
  return use * keep + (1 - use);
}
}  // namespace

std::pair<torch::Tensor, torch::Tensor> OursNetImpl::Volumes(torch::Tensor ref, torch::Tensor qry,
                                                             bool train) {
  const OursConfig& c = config;
  const int64_t b = ref.size(0), s = c.feature_size;
  if (train && c.mask == "2d") {
    // Ablation: mask RGB patches (one per feature cell) instead of voxels.
    for (torch::Tensor* img : {&ref, &qry}) {
      torch::Tensor m = RandomMask({b, 1, s, s}, c.mask_ratio, c.mask_prob);
      *img = *img * F::interpolate(m, F::InterpolateFuncOptions()
                                          .size(std::vector<int64_t>{img->size(2), img->size(3)})
                                          .mode(torch::kNearest));
    }
  }
  // Both views through the shared encoder and lifting in one batch.
  torch::Tensor x = encoder(torch::cat({ref, qry}, 0));
  x = lift(x);
  x = torch::relu(x + res2d_bn_b(res2d_b(torch::relu(res2d_bn_a(res2d_a(x))))));
  x = x + pos_enc;
  torch::Tensor fr = x.slice(0, 0, b).flatten(2).transpose(1, 2);  // [B, N, C]
  torch::Tensor fq = x.slice(0, b, 2 * b).flatten(2).transpose(1, 2);
  for (size_t i = 0; i < self_q->size(); ++i) {
    fq = self_q[i]->as<AttentionLayer>()->forward(fq, fq);
    fr = self_r[i]->as<AttentionLayer>()->forward(fr, fr);
    torch::Tensor nq = cross_q[i]->as<AttentionLayer>()->forward(fq, fr);
    torch::Tensor nr = cross_r[i]->as<AttentionLayer>()->forward(fr, fq);
    fq = nq;
    fr = nr;
  }
  auto to_volume = [&](const torch::Tensor& f) {
    torch::Tensor v = f.transpose(1, 2).reshape({b, c.c3d, s, s, s});  // C = C3d x D
    return torch::relu(res3d_skip(v) + res3d_bn_b(res3d_b(torch::relu(res3d_bn_a(res3d_a(v))))));
  };
  torch::Tensor vr = to_volume(fr), vq = to_volume(fq);
  if (train && c.mask == "3d") {
    vr = vr * RandomMask({b, 1, s, s, s}, c.mask_ratio, c.mask_prob);
    vq = vq * RandomMask({b, 1, s, s, s}, c.mask_ratio, c.mask_prob);
  }
  return {vr, vq};
}

torch::Tensor OursNetImpl::Embed(const torch::Tensor& vol) {
  const int64_t n = vol.size(0), ch = vol.size(1), s = vol.size(2);
  if (!config.aggregation) return F::normalize(vol.flatten(2), F::NormalizeFuncOptions().dim(1));
  // Flatten along D, H and W onto 8 x 8 planes (channels x slices as plane channels).
  torch::Tensor along_d = vol.reshape({n, ch * s, s, s});
  torch::Tensor along_h = vol.permute({0, 1, 3, 2, 4}).reshape({n, ch * s, s, s});
  torch::Tensor along_w = vol.permute({0, 1, 4, 2, 3}).reshape({n, ch * s, s, s});
  torch::Tensor a = agg2(torch::relu(agg1(torch::cat({along_d, along_h, along_w}, 1))));
  return F::normalize(a, F::NormalizeFuncOptions().dim(1));
}

torch::Tensor OursNetImpl::Rotate(const torch::Tensor& vol, const torch::Tensor& rots) {
  const int64_t n = vol.size(0);
  torch::Tensor theta =
      torch::cat({rots.transpose(1, 2), torch::zeros({n, 3, 1}, rots.options())}, 2);
  torch::Tensor grid = F::affine_grid(theta, vol.sizes(), /*align_corners=*/false);
  return F::grid_sample(vol, grid,
                        F::GridSampleFuncOptions()
                            .mode(torch::kBilinear)  // trilinear for 5D input
                            .padding_mode(torch::kZeros)
                            .align_corners(false));
}

torch::Tensor OursNetImpl::Score(const torch::Tensor& vol_q, const torch::Tensor& vol_r,
                                 const torch::Tensor& rots, int64_t chunk) {
  const torch::Tensor eq = Embed(vol_q);  // [1, C2, H, W] or [1, C, L]
  std::vector<torch::Tensor> out;
  const int64_t m = rots.size(0);
  for (int64_t i = 0; i < m; i += chunk) {
    const int64_t k = std::min(chunk, m - i);
    torch::Tensor r = rots.slice(0, i, i + k);
    torch::Tensor rotated = Rotate(vol_r.expand({k, -1, -1, -1, -1}), r);
    torch::Tensor er = Embed(rotated);
    out.push_back((er * eq).sum(1).flatten(1).mean(1));
  }
  return torch::cat(out);
}

torch::Tensor OursNetImpl::BatchScores(const torch::Tensor& vr, const torch::Tensor& vq,
                                       const torch::Tensor& rots) {
  const int64_t b = rots.size(0), m = rots.size(1);
  const torch::Tensor eq = Embed(vq);  // [B, ...]
  torch::Tensor rotated =
      Rotate(vr.unsqueeze(1)
                 .expand({b, m, -1, -1, -1, -1})
                 .reshape({b * m, vr.size(1), vr.size(2), vr.size(3), vr.size(4)}),
             rots.reshape({b * m, 3, 3}));
  torch::Tensor er = Embed(rotated);
  er = er.view({b, m, er.size(1), -1});
  return (er * eq.view({b, 1, eq.size(1), -1})).sum(2).mean(2);
}

}  // namespace grop::ours
