// Fast verification of rotation hypotheses for the 3D-aware method, equal to OursNet::Score up to
// float rounding.
//
// The naive path rotates the 16 x 8 x 8 x 8 reference volume per hypothesis (affine grid +
// trilinear grid sample: ~1 MFLOP) and then applies the aggregation's first 1x1 conv on the
// 384-channel planes (~0.8 MFLOP). That conv is linear, and the rotation only resamples space, so
// the two commute: per pair, the conv's weights are applied to every reference voxel once,
// U[axis][slice][y][k] = sum_c W1[k, axis, c, slice] V_r[c, y] (a [512 x 16] x [16 x 768] product),
// and per hypothesis each output voxel x = (d, h, w) gathers, at its sample point R^T x, the
// trilinear blend of three precomputed 32-vectors (slice d of axis D, h of H, w of W) into the
// plane positions (h, w), (d, w) and (d, h) (fast_verify.cc says how the loop is arranged). That is
// ~0.4 MFLOP of contiguous 32-float blends per hypothesis, then ReLU, the second 1x1 conv,
// normalisation and the cosine with the query as before. Zero padding is exact: corners outside the
// volume contribute nothing, as in grid_sample.
#pragma once

#include <torch/torch.h>

#include "methods/ours/model.h"

namespace grop::ours {

class FastVerifier {
 public:
  // Whether the configuration has what the fast path needs: agg_dim 16, 32 or 64, or, for the
  // ablation without the aggregation module (cosine on the raw volumes), c3d_out 16 or 32.
  static bool Supports(const OursConfig& c) {
    return c.aggregation ? (c.agg_dim == 16 || c.agg_dim == 32 || c.agg_dim == 64)
                         : (c.c3d_out == 16 || c.c3d_out == 32);
  }
  // Whether FastTrainScores (below) handles the configuration: the aggregation module with an
  // agg_dim Supports admits.
  static bool SupportsTraining(const OursConfig& c) { return c.aggregation && Supports(c); }
  // Precomputes the per-pair tables. vol_q, vol_r: [1, C, S, S, S].
  FastVerifier(OursNet& net, const torch::Tensor& vol_q, const torch::Tensor& vol_r);
  // Scores [M] of rotations rots [M, 3, 3] (query from reference), parallel over hypotheses with
  // LibTorch's intra-op threads.
  torch::Tensor Score(const torch::Tensor& rots) const;

 private:
  int s_ = 8, k_ = 32;
  bool raw_ = false;          // aggregation=false: u_ is the reference volume [S^3][C]
  std::vector<float> u_;      // [3][S][S^3][K]: axis, slice, reference voxel, channel
  std::vector<float> b1_;     // [K]
  std::vector<float> w2_;     // [K][K]
  std::vector<float> b2_;     // [K]
  std::vector<float> query_;  // [S*S][K] (raw: [S^3][C]), L2-normalised query embedding
};

// Training's scores, differentiable: [B, M] for per-pair hypotheses rots [B, M, 3, 3] (query from
// reference; constants, no gradient) and volumes vr, vq [B, C, S, S, S], equal to rotating every
// reference volume by grid sampling and aggregating it (the paper's path, OursNet::Rotate then
// Embed) up to float rounding, with the gradients of the volumes and of both aggregation convs.
// The same commutation as FastVerifier: the first conv is applied to the reference voxels once
// per pair (in autograd), a custom autograd function gathers its trilinear blends into each
// hypothesis's planes (forward) and scatters the planes' gradients back (backward), and ReLU, the
// second conv, the normalisation and the cosine run in autograd on [B, M, S*S, K] planes instead
// of [B*M, 3*C*S, S, S] ones. Needs FastVerifier::SupportsTraining. The sums' order does not
// depend on the thread count.
torch::Tensor FastTrainScores(OursNet& net, const torch::Tensor& vr, const torch::Tensor& vq,
                              const torch::Tensor& rots);

}  // namespace grop::ours
