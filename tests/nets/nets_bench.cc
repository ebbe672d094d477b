// Speed of the pretrained networks (nets/): LighterGlue matching a pair of 512-keypoint sets with
// the shipped weights, range(0) threads. Random inputs: the work does not depend on the values.
#include <benchmark/benchmark.h>

#include "nets/lighterglue.h"

namespace {

void BM_LighterGlueMatch(benchmark::State& state) {
  torch::manual_seed(0);
  torch::set_num_threads(static_cast<int>(state.range(0)));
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
BENCHMARK(BM_LighterGlueMatch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
