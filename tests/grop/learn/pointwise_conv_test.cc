// learn::PointwiseConv2d / PointwiseConv3d (grop/learn/pointwise_conv.h): the 1x1 convolution
// as a matrix product, the same to float rounding, the same parameters, and the same bits at any
// thread count.
#include "grop/learn/pointwise_conv.h"

#include <gtest/gtest.h>

#include "grop/learn/tensor.h"

namespace grop::learn {
namespace {

namespace F = torch::nn::functional;

TEST(PointwiseConv, EqualsTheConvolutionWithTheSameParameters) {
  torch::manual_seed(3);
  PointwiseConv2d p(24, 40);
  const torch::Tensor x = torch::randn({3, 24, 17, 9});
  const torch::Tensor want = F::conv2d(x, p->weight, F::Conv2dFuncOptions().bias(p->bias));
  const torch::Tensor got = p(x);
  ASSERT_EQ(got.sizes(), want.sizes());
  EXPECT_LT((got - want).abs().max().item<double>(), 1e-5);
  // The parameters are a Conv2d's: the same names and shapes, so weights files load unchanged.
  torch::nn::Conv2d c(torch::nn::Conv2dOptions(24, 40, 1));
  const auto pp = p->named_parameters(), cp = c->named_parameters();
  ASSERT_EQ(pp.size(), cp.size());
  for (const auto& kv : cp) {
    ASSERT_TRUE(pp.contains(kv.key())) << kv.key();
    EXPECT_EQ(pp[kv.key()].sizes(), kv.value().sizes()) << kv.key();
  }

  PointwiseConv3d q(torch::nn::Conv3dOptions(8, 5, 1).bias(false));
  const torch::Tensor v = torch::randn({2, 8, 6, 7, 5});
  const torch::Tensor want3 = F::conv3d(v, q->weight);
  EXPECT_LT((q(v) - want3).abs().max().item<double>(), 1e-5);
}

TEST(PointwiseConv, GradientsAreTheConvolutionsGradients) {
  torch::manual_seed(4);
  PointwiseConv2d p(6, 4);
  const torch::Tensor x = torch::randn({2, 6, 5, 5}, torch::requires_grad());
  const torch::Tensor w = p->weight.detach().clone().requires_grad_(true);
  const torch::Tensor b = p->bias.detach().clone().requires_grad_(true);
  const torch::Tensor g = torch::randn({2, 4, 5, 5});
  (p(x) * g).sum().backward();
  const torch::Tensor gx = x.grad().clone();
  x.mutable_grad().zero_();
  (F::conv2d(x, w, F::Conv2dFuncOptions().bias(b)) * g).sum().backward();
  EXPECT_LT((gx - x.grad()).abs().max().item<double>(), 1e-5);
  EXPECT_LT((p->weight.grad() - w.grad()).abs().max().item<double>(), 1e-5);
  EXPECT_LT((p->bias.grad() - b.grad()).abs().max().item<double>(), 1e-5);
}

// The reason the module exists: LibTorch's own 1x1 convolution differs in the last bits between
// 1 and 2 threads on inputs this size; the matrix product does not.
TEST(PointwiseConv, TheSameBitsAtOneAndTwoThreads) {
  torch::manual_seed(5);
  torch::NoGradGuard ng;
  PointwiseConv2d p(64, 64);
  PointwiseConv3d q(32, 16);
  const torch::Tensor x = torch::randn({4, 64, 32, 32}), v = torch::randn({2, 32, 16, 16, 16});
  const int before = SetTorchThreads(1);
  const torch::Tensor a = p(x), a3 = q(v);
  SetTorchThreads(2);
  const torch::Tensor b = p(x), b3 = q(v);
  SetTorchThreads(before);
  EXPECT_TRUE(torch::equal(a, b));
  EXPECT_TRUE(torch::equal(a3, b3));
}

TEST(PointwiseConv, RefusesLayersThatAreNotPointwise) {
  EXPECT_THROW(PointwiseConv2d(torch::nn::Conv2dOptions(4, 4, 3)), std::invalid_argument);
  EXPECT_THROW(PointwiseConv2d(torch::nn::Conv2dOptions(4, 4, 1).stride(2)), std::invalid_argument);
  EXPECT_THROW(PointwiseConv2d(torch::nn::Conv2dOptions(4, 4, 1).padding(1)),
               std::invalid_argument);
  EXPECT_THROW(PointwiseConv2d(torch::nn::Conv2dOptions(4, 4, 1).groups(2)), std::invalid_argument);
  EXPECT_THROW(PointwiseConv3d(torch::nn::Conv3dOptions(4, 4, {1, 1, 3})), std::invalid_argument);
  PointwiseConv2d p(4, 2);
  EXPECT_THROW(p(torch::zeros({1, 3, 2, 2})), std::invalid_argument);  // channels
  EXPECT_THROW(p(torch::zeros({4, 2, 2})), std::invalid_argument);     // rank
}

}  // namespace
}  // namespace grop::learn
