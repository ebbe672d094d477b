// The 3D-aware hypothesis-and-verification network (Zhao, Zhang, Salzmann, ICLR 2024, Sec. 3;
// architecture details from the authors' code as summarised in PROTOCOL.md).
//
//   crop (3 x S x S) --encoder--> C_enc x 8 x 8 --lifting (1x1 conv, 2D residual block,
//   sine-cosine positional encoding)--> C x 8 x 8 --3D reasoning (L blocks: self-attention per
//   view, then cross-attention both ways; GEGLU feed-forward over [token, message]; LayerNorm)-->
//   C x 8 x 8 --reshape--> C3d x D x H x W (C = C3d * D) --3D residual block--> C3d' x 8 x 8 x 8.
//
// Verification of a hypothesis dR (query from reference): the reference volume is rotated by dR
// with trilinear sampling and zero padding while the query volume stays fixed; each volume is
// flattened along each of its three spatial axes onto 8 x 8 planes (3 * C3d' * 8 channels), a
// 1x1 conv to C2d, ReLU, 1x1 conv to C2d and per-position L2 normalisation give the embeddings,
// and the score is their cosine similarity averaged over the 64 positions (paper Eq. 4).
//
// Volume axes: voxel (d, h, w) is the camera-frame point (x, y, z) = (w, h, d) in normalised
// [-1, 1] coordinates (OpenCV camera axes: x along image columns, y along rows, z forward), so a
// camera-frame rotation acts on the volume directly. The rotated reference volume at query-frame
// point y samples the reference volume at dR^T y (affine_grid with theta = [dR^T | 0]).
//
// The encoder is a component: no pretrained weights can be fetched here, so the default is a
// CNN trained from scratch; any module mapping [B, 3, S, S] to [B, C_enc, 8, 8] can replace it.
#pragma once

#include <torch/torch.h>

#include <string>

#include "grop/json_fields.h"
#include "grop/learn/pointwise_conv.h"
#include "grop/rotation.h"
#include "methods/ours/config.h"
#include "nets/xfeat.h"

namespace grop::ours {

// The image encoder, [B, 3, S, S] (normalised crops) -> [B, enc_channels, feature_size,
// feature_size]. encoder "cnn": stride-2 stages of (3x3 conv, BN, ReLU, 3x3 conv, BN, ReLU) from
// 32 channels doubling to enc_channels, as many as bring input_size down to feature_size.
// encoder "xfeat": XFeat's descriptors (nets/xfeat.h; XFeat turns the input grey and
// instance-normalises it, so the crops' normalisation does not matter), average-pooled to
// feature_size, L2-normalised per cell and scaled by sqrt(64) = 8 (unit variance per channel on
// average). The weights come from the shipped ONNX file at construction; a trained model's
// weights file holds them too (float16, as the rest).
struct CnnEncoderImpl : torch::nn::Module {
  explicit CnnEncoderImpl(const OursConfig& c);
  torch::Tensor forward(torch::Tensor x);
  torch::nn::Sequential body{nullptr};
  nets::XFeat xfeat{nullptr};
  int xfeat_pool = 1;  // average pooling of XFeat's map down to feature_size
  bool frozen = false;
};
TORCH_MODULE(CnnEncoder);

// LoFTR-style attention layer with a GEGLU feed-forward over [x, message].
struct AttentionLayerImpl : torch::nn::Module {
  AttentionLayerImpl(int dim, int heads, int ffn_mult);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& source);
  int heads;
  torch::nn::Linear q{nullptr}, k{nullptr}, v{nullptr}, merge{nullptr}, ffn_in{nullptr},
      ffn_out{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
};
TORCH_MODULE(AttentionLayer);

struct OursNetImpl : torch::nn::Module {
  explicit OursNetImpl(const OursConfig& c);

  // Images [B, 3, S, S] (normalised, see learn/tensor.h) of both views to their volumes
  // [B, c3d_out, D, H, W]. `train` applies the configured masking with `gen`'s randomness.
  std::pair<torch::Tensor, torch::Tensor> Volumes(torch::Tensor ref, torch::Tensor qry, bool train);
  // Embedding of volumes [N, C, D, H, W] -> [N, agg_dim, H, W], L2-normalised per position
  // (or the normalised raw volume flattened to [N, C, D*H*W] without aggregation).
  torch::Tensor Embed(const torch::Tensor& vol);
  // Rotates reference volumes by hypotheses: vol [N, C, D, H, W], rots [N, 3, 3] (query from
  // reference) -> [N, C, D, H, W].
  torch::Tensor Rotate(const torch::Tensor& vol, const torch::Tensor& rots);
  // Scores [M] of hypotheses rots [M, 3, 3] for one pair (vol_q, vol_r: [1, C, D, H, W]),
  // evaluated `chunk` hypotheses at a time.
  torch::Tensor Score(const torch::Tensor& vol_q, const torch::Tensor& vol_r,
                      const torch::Tensor& rots, int64_t chunk = 2048);
  // Scores [B, M] of per-pair hypotheses rots [B, M, 3, 3] for volumes vr, vq [B, C, D, H, W],
  // all at once and differentiable: training's paper path (train_scoring=grid), every reference
  // volume rotated (Rotate) and embedded (Embed). fast_verify.h's FastTrainScores equals it up to
  // float rounding.
  torch::Tensor BatchScores(const torch::Tensor& vr, const torch::Tensor& vq,
                            const torch::Tensor& rots);

  OursConfig config;
  CnnEncoder encoder{nullptr};
  // 1x1 layers as learn::PointwiseConv2d: results independent of the thread count.
  learn::PointwiseConv2d lift{nullptr};
  torch::nn::Conv2d res2d_a{nullptr}, res2d_b{nullptr};
  torch::nn::BatchNorm2d res2d_bn_a{nullptr}, res2d_bn_b{nullptr};
  torch::nn::ModuleList self_q, self_r, cross_q, cross_r;
  torch::nn::Conv3d res3d_a{nullptr}, res3d_b{nullptr};
  learn::PointwiseConv3d res3d_skip{nullptr};
  torch::nn::BatchNorm3d res3d_bn_a{nullptr}, res3d_bn_b{nullptr};
  learn::PointwiseConv2d agg1{nullptr}, agg2{nullptr};
  torch::Tensor pos_enc;  // [1, dim, H, W] buffer
};
TORCH_MODULE(OursNet);

// The queries [B, 3, S, S] turned in-plane for OursConfig::turns: [turns * B, 3, S, S], turn-major
// (entry t * B + i is query i turned by TurnDeg(t, turns)). A turn by theta is RotZ(theta) in
// OpenCV camera axes about the tensor's centre (clockwise on screen for theta > 0, as
// view_loader.h's RotateInplane): quarter turns are exact permutations, others bilinear with
// the normalised crops' padding value (-1) outside.
torch::Tensor TurnQueries(const torch::Tensor& qry, int turns);
inline double TurnDeg(int t, int turns) {
  return 360.0 * t / turns;
}
// That turn as a rotation, RotZ(TurnDeg(t, turns)): a turned query's rotation is TurnRotation R,
// so an answer for turned query t is undone by TurnRotation(t, turns).transpose().
inline Mat3 TurnRotation(int t, int turns) {
  return RotZ(RadFromDeg(TurnDeg(t, turns)));
}

// 2D sine-cosine positional encoding [1, dim, h, w] (Vaswani et al.; x and y halves).
torch::Tensor SineCosinePositionalEncoding(int dim, int h, int w);

}  // namespace grop::ours
