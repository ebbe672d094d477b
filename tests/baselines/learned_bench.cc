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

// range(0): rotations scored per pair, range(1): threads. Pair encoding included.
void BM_RelPosePair(benchmark::State& state) {
  torch::manual_seed(0);
  torch::set_num_threads(static_cast<int>(state.range(1)));
  const RelPoseConfig c = Shipped<RelPoseConfig>("relpose", RelPoseDefaultWeightsPath());
  RelPoseNet net{c};
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor grid = grop::learn::RotationsToTensor(
      grop::SuperFibonacciRotations(static_cast<int>(state.range(0))));
  const torch::Tensor grid_e = net->RotationEmbedding(grid);
  const torch::Tensor a = Crop(c.pair.backbone.input_size), b = Crop(c.pair.backbone.input_size);
  for (auto _ : state) {
    const torch::Tensor pe = net->PairEmbedding(a, b);
    for (int64_t i = 0; i < grid_e.size(0); i += 10000)
      benchmark::DoNotOptimize(net->Scores(pe, grid_e.slice(0, i, i + 10000)).argmax());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RelPosePair)->Args({50000, 1})->Args({50000, 2})->Unit(benchmark::kMillisecond);

void BM_RegressPair(benchmark::State& state) {
  torch::manual_seed(0);
  torch::set_num_threads(static_cast<int>(state.range(0)));
  const RegressConfig c = Shipped<RegressConfig>("regress", RegressDefaultWeightsPath());
  RegressNet net{c};
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor a = Crop(c.pair.backbone.input_size), b = Crop(c.pair.backbone.input_size);
  for (auto _ : state) benchmark::DoNotOptimize(net->forward(a, b));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RegressPair)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Training throughput: one optimisation step of `grop train --method relpose|regress` (Loss,
// backward, AdamW over the trainable parameters) on a batch of 8 random pairs, with the shipped
// weights' configuration (its objective included: relpose's train_queries rotations per pair, its
// sampled positives and hard negatives; the frozen XFeat encoder), 2 LibTorch threads; compare
// with BM_OursTrainStep in grop_ours_bench. items_per_second = training pairs per second; the
// counter `rotations_per_pair` says what each relpose pair scored.
template <typename Learned, typename Config>
void TrainSteps(benchmark::State& state, const Config& c, int input_size) {
  torch::manual_seed(0);
  torch::set_num_threads(2);
  Learned model(c);
  model.module().train();
  std::vector<torch::Tensor> params;
  for (auto& p : model.module().parameters())
    if (p.requires_grad()) params.push_back(p);
  torch::optim::AdamW opt(params, torch::optim::AdamWOptions(3e-4));
  grop::learn::Batch b;
  const int64_t n = 8;
  b.ref = torch::randn({n, 3, input_size, input_size});
  b.qry = torch::randn({n, 3, input_size, input_size});
  grop::Rng rng(0, "bench");
  std::vector<grop::Mat3> gts;
  for (int64_t i = 0; i < n; ++i) {
    gts.push_back(grop::RandomRotation(rng));
    b.pair_ids.push_back(std::to_string(i));  // (not "p" + ...: a GCC 12 false -Wstringop-overflow)
  }
  b.R_gt = grop::learn::RotationsToTensor(gts);
  for (auto _ : state) {
    opt.zero_grad();
    torch::Tensor loss = model.Loss(b);
    loss.backward();
    opt.step();
    ++b.step;
  }
  state.SetItemsProcessed(n * state.iterations());
}

void BM_RelPoseTrainStep(benchmark::State& state) {
  const RelPoseConfig c = Shipped<RelPoseConfig>("relpose", RelPoseDefaultWeightsPath());
  TrainSteps<RelPoseLearned>(state, c, c.pair.backbone.input_size);
  state.counters["rotations_per_pair"] = c.train_queries;
}
BENCHMARK(BM_RelPoseTrainStep)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RegressTrainStep(benchmark::State& state) {
  const RegressConfig c = Shipped<RegressConfig>("regress", RegressDefaultWeightsPath());
  TrainSteps<RegressLearned>(state, c, c.pair.backbone.input_size);
}
BENCHMARK(BM_RegressTrainStep)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
