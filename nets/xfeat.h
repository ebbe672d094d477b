// XFeat (Potje, Cadar, Araujo, Martins, Nascimento: "XFeat: Accelerated Features for Lightweight
// Image Matching", CVPR 2024) in LibTorch: the backbone and its three heads, with the published
// weights (nets/weights/xfeat.onnx, Apache-2.0, provenance in nets/weights/README.md), and the
// keypoint extraction of the authors' `detectAndCompute` / `extractDense` on top.
//
// The network, as the published graph computes it (checked node by node at load, see LoadOnnx):
//   grey  = mean of R, G, B (plain mean, not luminance weights), then InstanceNorm (eps 1e-5, no
//           affine): zero mean, unit variance over each image;
//   block1: 3x3 convs 1->4 (s1), 4->8 (s2), 8->8 (s1), 8->24 (s2), each + ReLU   [24, H/4, W/4]
//   skip1:  4x4 average pooling of grey, 1x1 conv 1->24, added to block1's output
//   block2: 3x3 24->24, 24->24                                                   [24, H/4, W/4]
//   block3: 3x3 24->64 (s2), 3x3 64->64, 1x1 64->64                              [64, H/8, W/8]
//   block4: 3x3 64->64 (s2), 3x3 64->64, 3x3 64->64                              [64, H/16]
//   block5: 3x3 64->128 (s2), 3x3 128->128, 3x3 128->128, 1x1 128->64            [64, H/32]
//   fusion: block4 and block5 upsampled bilinearly to H/8 (half-pixel, align_corners=False),
//           summed with block3; 3x3 64->64, 3x3 64->64 (+ReLU), 1x1 64->64: the descriptors
//   heads:  reliability = sigmoid(1x1 64->64, 1x1 64->64, 1x1 64->1 on the descriptors);
//           keypoint logits = 1x1 64->64 x3 (+ReLU), 1x1 64->65 on the 8x8 pixel-unshuffled grey
//           (channel iy * 8 + ix is pixel (8 cx + ix, 8 cy + iy); channel 64 is the dustbin).
// The batch norms of the original (affine=False) are folded into the convolutions of the
// published file, so every conv has a bias here and no batch norm remains. The fine matcher MLP
// of the original (semi-dense offsets) is not in the published file.
//
// Pixel convention: keypoints are in the input image's pixels, centres at integer coordinates
// (GROP's K convention).
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <string>

#include "grop/learn/pointwise_conv.h"
#include "nets/onnx_weights.h"

namespace grop::nets {

// The shipped weights: <source>/nets/weights/xfeat.onnx.
std::string XFeatDefaultPath();

struct XFeatOutput {
  torch::Tensor descriptors;      // [B, 64, H/8, W/8], as the network gives them (not normalised)
  torch::Tensor keypoint_logits;  // [B, 65, H/8, W/8]
  torch::Tensor reliability;      // [B, 1, H/8, W/8], in (0, 1)
};

struct XFeatImpl : torch::nn::Module {
  XFeatImpl();  // weights uninitialised until LoadOnnx
  // The published weights; every layer's tensor is matched by graph order, its kernel, stride and
  // padding compared with the graph's Conv node and its shape checked (FormatError naming the
  // file and the tensor otherwise).
  void LoadOnnx(const OnnxWeights& onnx);
  // rgb: [B, 3, H, W], RGB in [0, 1], H and W multiples of 32.
  XFeatOutput forward(const torch::Tensor& rgb);
  // Only the descriptor map (skips the keypoint head): [B, 64, H/8, W/8].
  torch::Tensor Descriptors(const torch::Tensor& rgb);
  // The backbone's convs in graph order (27), for tests and fine-tuning.
  std::vector<torch::nn::Conv2d> Convs() const;

  torch::nn::Sequential block1{nullptr}, block2{nullptr}, block3{nullptr}, block4{nullptr},
      block5{nullptr}, block_fusion{nullptr}, heatmap_head{nullptr}, keypoint_head{nullptr};
  learn::PointwiseConv2d skip1{nullptr};

 private:
  torch::Tensor Grey(const torch::Tensor& rgb) const;
  torch::Tensor Fused(const torch::Tensor& grey);
};
TORCH_MODULE(XFeat);

// XFeat with the weights of `file` (default: the shipped file), in eval mode, gradients off.
XFeat LoadXFeat(const std::filesystem::path& file = XFeatDefaultPath());

// The keypoint heatmap at full resolution from the logits [B, 65, h, w]: softmax over the 65
// channels, dustbin dropped, 8x8 cells unshuffled to [B, 1, 8h, 8w] (XFeat's get_kpts_heatmap).
torch::Tensor KeypointHeatmap(const torch::Tensor& logits);

struct XFeatKeypointOptions {
  int top_k = 1024;         // at most this many keypoints (highest scores first)
  double threshold = 0.05;  // heatmap value a keypoint must exceed (XFeat's default)
  int nms_size = 5;         // non-maximum suppression window, pixels (odd)
  bool subpixel = true;     // refine each peak by the 3x3 quadratic fit of the heatmap
  std::string interpolation = "bicubic";  // descriptor sampling: bicubic (XFeat) | bilinear
  void Check() const;                     // throws UsageError
};

struct XFeatKeypoints {
  torch::Tensor xy;           // [N, 2] float32 pixels (x, y), centre convention
  torch::Tensor scores;       // [N]: heatmap value x reliability at the keypoint (XFeat's score)
  torch::Tensor descriptors;  // [N, 64] float32, L2-normalised
};

// XFeat's detectAndCompute on one image's outputs (batch item `b`): heatmap peaks by NMS above
// the threshold, scored by heatmap (nearest) x reliability (bilinear), the top_k best (ties by
// position), descriptors sampled at the keypoints and L2-normalised. `valid` (optional,
// [H, W] bool) keeps only keypoints on true pixels (GROP's crop content mask).
XFeatKeypoints DetectAndCompute(const XFeatOutput& out, int64_t b,
                                const XFeatKeypointOptions& options,
                                const torch::Tensor& valid = {});

// XFeat's extractDense: the top_k cells of the H/8 map by reliability (ties by index), each a
// point at the cell's centre (8 cx + 3.5, 8 cy + 3.5) with its L2-normalised descriptor.
// `valid` as above, tested at the cell centre's pixel.
XFeatKeypoints ExtractDense(const XFeatOutput& out, int64_t b, int top_k,
                            const torch::Tensor& valid = {});

}  // namespace grop::nets
