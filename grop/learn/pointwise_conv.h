// 1x1 convolutions whose results do not depend on LibTorch's thread count.
//
// Debian's LibTorch 1.13 computes 2D and 3D 1x1 convolutions on the CPU by a path whose float
// sums change with the intra-op thread count: the same layer on the same input differs by up to
// 6e-5 between 1 and 2 threads. With OpenBLAS's thread dependence (learn::SetTorchThreads) it
// moved a method's answers by hundredths of a degree, and a few pairs of the full list by degrees.
// A matrix product over the channels is the same arithmetic, and is bit-identical at any thread
// count while OpenBLAS runs on one thread (learn::SetTorchThreads), as are the 3x3 and 3x3x3
// convolutions, softmax, norms and grid sampling (measured op by op, README, Determinism). So
// every 1x1 layer of the learned methods and of the pretrained networks is one of these modules: a
// Conv2d / Conv3d (same parameters, same state-dict names, so every weights file loads unchanged)
// whose forward is that matrix product.
#pragma once

#include <torch/torch.h>

namespace grop::learn {

// x [B, C_in, spatial...] -> [B, C_out, spatial...]:
// out[b, o] = sum_c weight[o, c] x[b, c] + bias[o], weight [C_out, C_in, 1...] (bias may be
// undefined). The convolution's result to float rounding; gradients flow as through it.
torch::Tensor PointwiseForward(const torch::Tensor& weight, const torch::Tensor& bias,
                               const torch::Tensor& x);

// Both throw std::invalid_argument unless the options describe a 1x1 (1x1x1) kernel with stride
// 1, padding 0, dilation 1 and one group (the layers the matrix product is exact for).
class PointwiseConv2dImpl : public torch::nn::Conv2dImpl {
 public:
  explicit PointwiseConv2dImpl(const torch::nn::Conv2dOptions& options);
  PointwiseConv2dImpl(int64_t in_channels, int64_t out_channels)
      : PointwiseConv2dImpl(torch::nn::Conv2dOptions(in_channels, out_channels, 1)) {}
  torch::Tensor forward(const torch::Tensor& x) { return PointwiseForward(weight, bias, x); }
};
TORCH_MODULE(PointwiseConv2d);

class PointwiseConv3dImpl : public torch::nn::Conv3dImpl {
 public:
  explicit PointwiseConv3dImpl(const torch::nn::Conv3dOptions& options);
  PointwiseConv3dImpl(int64_t in_channels, int64_t out_channels)
      : PointwiseConv3dImpl(torch::nn::Conv3dOptions(in_channels, out_channels, 1)) {}
  torch::Tensor forward(const torch::Tensor& x) { return PointwiseForward(weight, bias, x); }
};
TORCH_MODULE(PointwiseConv3d);

}  // namespace grop::learn
