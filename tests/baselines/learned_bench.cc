// Speed of the learned baselines per pair in their shipped configurations (the config.json
// beside methods/weights/{relpose,regress}-grop-synth/weights.pt): RelPose scoring a
// 50,000-rotation equivolumetric grid (the grid's rotation embedding is made once per method, as
// RelPoseMethod does) and direct regression, the pair's encoding included. Random weights: speed
// does not depend on their values. Compare with BM_OursFastScore/50000 in grop_ours_bench.
#include <benchmark/benchmark.h>

#include "baselines/learned/regress.h"
#include "baselines/learned/relpose.h"
#include "grop/learn/tensor.h"
#include "grop/rotation.h"
#include "tests/grop/learn/train_step_bench.h"

namespace {

using namespace grop::baselines;

// The model configuration of a shipped method's weights (its config.json, as the method reads it).
template <typename Config>
Config Shipped(const std::string& method, const std::string& weights) {
  return Config::FromJson(grop::learn::LocateWeights(method, "", weights).model);
}

torch::Tensor Crop(int size) {
  return torch::randn({1, 3, size, size});
}

// range(0): rotations scored per pair, range(1): threads. Pair encoding included. One search:
// `relpose` with its defaults (turn_back 1, turn_back_spread 20) makes 4 a pair, the first answer
// and the three turned-back queries, each with its mode's mean (mode_deg 15).
void BM_RelPosePair(benchmark::State& state) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(static_cast<int>(state.range(1)));
  const RelPoseConfig c = Shipped<RelPoseConfig>("relpose", RelPoseDefaultWeightsPath());
  RelPoseNet net{c};
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor grid = grop::learn::RotationsToTensor(
      grop::SuperFibonacciRotations(static_cast<int>(state.range(0))));
  const torch::Tensor grid_e = net->RotationEmbedding(grid);
  const torch::Tensor a = Crop(c.pair.backbone.input_size), b = Crop(c.pair.backbone.input_size);
  // The method's own chunk default and scoring (RelPoseGridScores, the chunks over the threads).
  const int64_t chunk = grop::Options("relpose", RelPoseMethodInfo().options).Int("chunk");
  for (auto _ : state) {
    const torch::Tensor pe = net->PairEmbedding(a, b);
    benchmark::DoNotOptimize(RelPoseGridScores(net, pe, grid_e, chunk).argmax());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RelPosePair)->Args({50000, 1})->Args({50000, 2})->Unit(benchmark::kMillisecond);

void BM_RegressPair(benchmark::State& state) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(static_cast<int>(state.range(0)));
  const RegressConfig c = Shipped<RegressConfig>("regress", RegressDefaultWeightsPath());
  RegressNet net{c};
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor a = Crop(c.pair.backbone.input_size), b = Crop(c.pair.backbone.input_size);
  for (auto _ : state) benchmark::DoNotOptimize(net->forward(a, b));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RegressPair)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Training throughput: one optimisation step of `grop train --method relpose|regress` on a batch
// of 8 random pairs (grop/learn/train_step_bench.h), with the shipped weights' configuration (its
// objective included: relpose's train_queries rotations per pair, its sampled positives and hard
// negatives; the frozen XFeat encoder), 2 LibTorch threads; compare with BM_OursTrainStep in
// grop_ours_bench. items_per_second = training pairs per second; the counter
// `rotations_per_pair` says what each relpose pair scored.
void BM_RelPoseTrainStep(benchmark::State& state) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(2);
  const RelPoseConfig c = Shipped<RelPoseConfig>("relpose", RelPoseDefaultWeightsPath());
  RelPoseLearned model(c);
  grop::learn::bench::TimeTrainSteps(state, model);
  state.counters["rotations_per_pair"] = c.train_queries;
}
BENCHMARK(BM_RelPoseTrainStep)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RegressTrainStep(benchmark::State& state) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(2);
  RegressLearned model(Shipped<RegressConfig>("regress", RegressDefaultWeightsPath()));
  grop::learn::bench::TimeTrainSteps(state, model);
}
BENCHMARK(BM_RegressTrainStep)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
