// Speed of the pretrained networks (nets/), with the shipped weights, range(0) LibTorch threads;
// random inputs (the work does not depend on the values):
//   BM_XFeatForward/T   the network on the 5 crops one xfeat-lg pair puts through it (the
//                       reference and 4 query turns, 256 x 256); items = crops
//   BM_XFeatKeypoints   detectAndCompute on one crop's outputs (heatmap, NMS, sampling)
//   BM_LighterGlueMatch/T  LighterGlue matching two 512-keypoint sets
#include <benchmark/benchmark.h>

#include "grop/learn/tensor.h"
#include "nets/lighterglue.h"
#include "nets/xfeat.h"

namespace {

void BM_LighterGlueMatch(benchmark::State& state) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(static_cast<int>(state.range(0)));
  grop::nets::LighterGlue net = grop::nets::LoadLighterGlue();
  const int64_t n = 512;
  const torch::Tensor k0 = torch::rand({n, 2}) * 640, k1 = torch::rand({n, 2}) * 640;
  const torch::Tensor d0 = torch::nn::functional::normalize(
      torch::randn({n, 64}), torch::nn::functional::NormalizeFuncOptions().dim(1));
  const torch::Tensor d1 = torch::nn::functional::normalize(
      torch::randn({n, 64}), torch::nn::functional::NormalizeFuncOptions().dim(1));
  for (auto _ : state) benchmark::DoNotOptimize(net->Match(k0, k1, d0, d1, 0.1));
  state.SetItemsProcessed(state.iterations());
}
void BM_XFeatForward(benchmark::State& state) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(static_cast<int>(state.range(0)));
  grop::nets::XFeat net = grop::nets::LoadXFeat();
  torch::InferenceMode inference;
  const torch::Tensor x = torch::rand({5, 3, 256, 256});
  for (auto _ : state) benchmark::DoNotOptimize(net->forward(x));
  state.SetItemsProcessed(5 * state.iterations());
}
BENCHMARK(BM_XFeatForward)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_XFeatKeypoints(benchmark::State& state) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(1);
  grop::nets::XFeat net = grop::nets::LoadXFeat();
  torch::InferenceMode inference;
  const grop::nets::XFeatOutput out = net->forward(torch::rand({1, 3, 256, 256}));
  grop::nets::XFeatKeypointOptions o;
  o.top_k = 4096;
  for (auto _ : state) benchmark::DoNotOptimize(grop::nets::DetectAndCompute(out, 0, o));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_XFeatKeypoints)->Unit(benchmark::kMillisecond);

BENCHMARK(BM_LighterGlueMatch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
