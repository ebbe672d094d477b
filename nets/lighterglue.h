// LighterGlue in LibTorch: the 3-layer LightGlue-style attention matcher that the XFeat authors
// trained for XFeat's 64-d descriptors (Potje et al., "XFeat: Accelerated Features for
// Lightweight Image Matching", CVPR 2024), on the architecture of LightGlue (Lindenberger,
// Sarlin, Pollefeys: "LightGlue: Local Feature Matching at Light Speed", ICCV 2023), with the
// published weights (nets/weights/lighterglue_L3.onnx, Apache-2.0, exported by
// noahzhy/xfeat_lightglue_onnx from verlab/accelerated_features' xfeat-lighterglue.pt).
//
// The network, as the published graph computes it (opset 17; D = 96, one head, head_dim 96;
// no early stopping, no point pruning, no flash attention):
//   input   kpts [B, N, 2] (x, y) and desc [B, N, 64] per image; the weights are shared between
//           the two images.
//   input_proj   Linear 64 -> 96 on the descriptors.
//   posenc  learnable Fourier features: p = kpts Wr (Linear 2 -> 48, no bias), each of the 48
//           frequencies repeated twice (interleaved) -> cos(p), sin(p) [B, 1, N, 96]. The graph
//           multiplies kpts by Wr as given: no normalisation inside it (see "Keypoints" below).
//   3 layers, each:
//     self-attention (per image): Wqkv Linear 96 -> 288, channels laid out as (head, d, q|k|v)
//           (q = channels 0, 3, 6, ...); rotary embedding on q and k: t cos + rot(t) sin with
//           rot(t)[2i] = -t[2i+1], rot(t)[2i+1] = t[2i]; attention softmax((q s)(k s)^T) v with
//           s = 96^-0.25 on each side; out_proj Linear 96 -> 96; x += ffn(cat(x, message)).
//     cross-attention (between images, bidirectional): shared to_qk and to_v Linear 96 -> 96,
//           sim = (qk0 s)(qk1 s)^T [B, 1, N0, N1]; m0 = softmax(sim, rows) v1, m1 = softmax(sim^T,
//           rows) v0; to_out Linear 96 -> 96; x_i += ffn(cat(x_i, m_i)).
//     ffn   Linear 192 -> 192, LayerNorm(192, eps 1e-5, affine), GELU (exact: x/2 (1 + erf(x /
//           sqrt 2)), not the tanh form), Linear 192 -> 96.
//   log-assignment (log_assignment.2 of the original, the last layer's): final_proj Linear
//           96 -> 96, divided by 96^0.25 on each side, sim = md0 md1^T; matchability Linear
//           96 -> 1 -> z; scores = log_softmax(sim, dim 2) + log_softmax(sim, dim 1)
//           + logsigmoid(z0) + logsigmoid(z1)^T  [B, N0, N1]. The published graph stops here; the
//           dustbin row and column of forward() (logsigmoid(-z), LightGlue's) are not in it.
//   filter  (the graph's): m0 = argmax over j, m1 = argmax over i; i is kept when m1[m0[i]] == i
//           (mutual), with score exp(scores[i, m0[i]]). The graph applies no score threshold:
//           it returns every mutual pair, i ascending; the authors' code then keeps score > 0.1
//           (LightGlue's filter_threshold, XFeat's min_conf), noahzhy's demo score > 0.5.
// 547,105 learned parameters (the README's 547,143 counts the graph's 38 constant scalars too).
//
// Precision. The scale factors, sqrt 2 and eps are the graph's float32 constants (96^-0.25 =
// 0.31947154, 96^0.25 = 3.1301692); the positional phases are computed in float64 (with pixel
// keypoints they reach 3,000 rad, where float32 loses 1e-4 rad), the rest in the weights' type.
// logsigmoid is the stable one (the graph: Log(Sigmoid), -inf below z = -88 in float32). On the
// reference pair the port in float32 gives the oracle's 195 matches, scores within 4e-5; in
// float64 within 3e-8 (the oracle's float32 storage).
//
// Keypoints. The port feeds the keypoints to Wr as given, exactly as the graph does, so that it
// reproduces the graph's outputs (the reference vectors in ../shared are pixel coordinates).
// The network was trained on normalised keypoints: the authors' path (verlab's XFeat
// match_lighterglue -> kornia's LightGlue, and LightGlue itself) normalises by
// NormalizeLighterGlueKeypoints below, (k - size / 2) / (max(W, H) / 2), about [-1, 1];
// noahzhy's onnx_runner.py instead divides by (W, H) before calling the ONNX ([0, 1], another
// convention). A method that wants the trained behaviour normalises first.
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <string>

#include "nets/onnx_weights.h"

namespace grop::nets {

// The shipped weights: <source>/nets/weights/lighterglue_L3.onnx.
std::string LighterGlueDefaultPath();

struct LighterGlueOptions {
  int64_t input_dim = 64;       // descriptor size in (XFeat: 64)
  int64_t descriptor_dim = 96;  // width of the transformer
  int64_t num_heads = 1;
  int64_t num_layers = 3;
  void Check() const;  // throws std::invalid_argument
};

// One self- or cross-attention block's feed-forward net on cat(x, message): ffn.0 Linear
// 2D -> 2D, ffn.1 LayerNorm(2D), ffn.2 GELU, ffn.3 Linear 2D -> D (the original's indices).
torch::nn::Sequential LighterGlueFfn(int64_t dim);

struct LighterGlueSelfBlockImpl : torch::nn::Module {
  LighterGlueSelfBlockImpl(int64_t dim, int64_t heads);
  // x [B, N, D]; cos, sin [B, 1, N, head_dim] (the positional encoding) -> [B, N, D].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& cos, const torch::Tensor& sin);

  int64_t heads, head_dim;
  torch::nn::Linear Wqkv{nullptr}, out_proj{nullptr};
  torch::nn::Sequential ffn{nullptr};
};
TORCH_MODULE(LighterGlueSelfBlock);

struct LighterGlueCrossBlockImpl : torch::nn::Module {
  LighterGlueCrossBlockImpl(int64_t dim, int64_t heads);
  // x0 [B, N0, D], x1 [B, N1, D] -> both updated.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x0, const torch::Tensor& x1);

  int64_t heads, head_dim;
  torch::nn::Linear to_qk{nullptr}, to_v{nullptr}, to_out{nullptr};
  torch::nn::Sequential ffn{nullptr};
};
TORCH_MODULE(LighterGlueCrossBlock);

// One of the layers: self-attention in each image, then cross-attention between them.
struct LighterGlueLayerImpl : torch::nn::Module {
  LighterGlueLayerImpl(int64_t dim, int64_t heads);
  LighterGlueSelfBlock self_attn{nullptr};
  LighterGlueCrossBlock cross_attn{nullptr};
};
TORCH_MODULE(LighterGlueLayer);

struct LighterGlueMatches {
  torch::Tensor matches;  // [K, 2] int64: (index in image 0, index in image 1), first ascending
  torch::Tensor scores;   // [K] in (0, 1]: exp of the pair's log-assignment score
};

struct LighterGlueImpl : torch::nn::Module {
  explicit LighterGlueImpl(const LighterGlueOptions& options = {});  // weights uninitialised
  // The published weights. Each Linear's weight is the second input of the graph's MatMul node of
  // that layer (found by the node's name, e.g. /net/transformers.0/self_attn/Wqkv/MatMul; the
  // second image's twin .../Wqkv_1/MatMul must use the same tensor), stored [in, out] and
  // transposed here; biases and LayerNorms by their names. Every shape is checked, and every
  // weight of the file must be used: FormatError naming the file and the tensor or node otherwise.
  void LoadOnnx(const OnnxWeights& onnx);

  // kpts [B, N, 2], desc [B, N, input_dim] per image (N >= 1) -> the log-assignment matrix
  // [B, N0 + 1, N1 + 1]: [:, :N0, :N1] as the published graph computes it, the last column
  // logsigmoid(-z0) (i unmatched), the last row logsigmoid(-z1), the corner 0.
  torch::Tensor forward(const torch::Tensor& kpts0, const torch::Tensor& kpts1,
                        const torch::Tensor& desc0, const torch::Tensor& desc1);

  // One pair, as the published graph's outputs: kpts [N, 2], desc [N, input_dim] (N may be 0),
  // of the weights' type (float32 as loaded; float64 after ->to(torch::kFloat64)). Mutual best
  // pairs of the assignment, kept when their score > threshold; threshold <= 0 keeps every mutual
  // pair (the graph's own behaviour). Runs in inference mode (the results are inference tensors:
  // read them, or clone() before updating them in place).
  LighterGlueMatches Match(const torch::Tensor& kpts0, const torch::Tensor& kpts1,
                           const torch::Tensor& desc0, const torch::Tensor& desc1,
                           double threshold = 0.0);

  LighterGlueOptions options;
  torch::nn::Linear input_proj{nullptr}, posenc_Wr{nullptr}, final_proj{nullptr},
      matchability{nullptr};
  std::vector<LighterGlueLayer> layers;  // registered as transformers.0, .1, ...
};
TORCH_MODULE(LighterGlue);

// LighterGlue with the weights of `file` (default: the shipped file), in eval mode, gradients off.
LighterGlue LoadLighterGlue(const std::filesystem::path& file = LighterGlueDefaultPath());

// LightGlue's keypoint normalisation (normalize_keypoints, as the authors' code applies it before
// the network): (k - (W, H) / 2) / (max(W, H) / 2), for pixel keypoints [..., 2] of a W x H image.
torch::Tensor NormalizeLighterGlueKeypoints(const torch::Tensor& kpts, int64_t width,
                                            int64_t height);

}  // namespace grop::nets
