#include "grop/learn/pointwise_conv.h"

#include <stdexcept>
#include <string>

namespace grop::learn {

namespace {

template <size_t D>
const torch::nn::ConvOptions<D>& CheckPointwise(const torch::nn::ConvOptions<D>& o) {
  auto ones = [](const torch::ExpandingArray<D>& a) {
    for (size_t i = 0; i < D; ++i)
      if ((*a)[i] != 1) return false;
    return true;
  };
  // kValid and kSame are no padding for a 1x1 kernel; an explicit padding must be zero.
  bool zero_pad = true;
  if (const auto* pad = c10::get_if<torch::ExpandingArray<D>>(&o.padding()))
    for (size_t i = 0; i < D; ++i) zero_pad = zero_pad && (**pad)[i] == 0;
  if (!ones(o.kernel_size()) || !ones(o.stride()) || !ones(o.dilation()) || !zero_pad ||
      o.groups() != 1)
    throw std::invalid_argument("PointwiseConv" + std::to_string(D) +
                                "d: needs a 1x1 kernel, stride 1, padding 0, dilation 1 and one "
                                "group");
  return o;
}

}  // namespace

torch::Tensor PointwiseForward(const torch::Tensor& weight, const torch::Tensor& bias,
                               const torch::Tensor& x) {
  const int64_t out = weight.size(0), in = weight.size(1);
  if (x.dim() != weight.dim() || x.size(1) != in)
    throw std::invalid_argument("PointwiseConv: expected a [B, " + std::to_string(in) + ", ...] " +
                                std::to_string(weight.dim()) + "-dimensional input");
  // [O, C] x [B, C, N] -> [B, O, N]: ATen expands the weight over the batch, one GEMM per item.
  torch::Tensor y = torch::matmul(weight.view({out, in}), x.reshape({x.size(0), in, -1}));
  if (bias.defined()) y = y + bias.view({1, out, 1});
  std::vector<int64_t> shape = x.sizes().vec();
  shape[1] = out;
  return y.view(shape);
}

PointwiseConv2dImpl::PointwiseConv2dImpl(const torch::nn::Conv2dOptions& options)
    : torch::nn::Conv2dImpl(CheckPointwise(options)) {}

PointwiseConv3dImpl::PointwiseConv3dImpl(const torch::nn::Conv3dOptions& options)
    : torch::nn::Conv3dImpl(CheckPointwise(options)) {}

}  // namespace grop::learn
