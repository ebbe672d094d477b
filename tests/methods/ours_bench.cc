// Speed of the 3D-aware verifier's hot paths with the default (paper-sized) configuration:
// encoding both views into volumes, and scoring hypotheses (rotate + aggregate + cosine).
// Random weights: speed does not depend on their values.
#include <benchmark/benchmark.h>

#include "grop/learn/tensor.h"
#include "grop/random.h"
#include "methods/ours/fast_verify.h"
#include "methods/ours/method.h"
#include "methods/ours/model.h"
#include "tests/grop/learn/train_step_bench.h"

namespace {

using grop::ours::OursConfig;
using grop::ours::OursNet;

void BM_OursVolumes(benchmark::State& state) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(static_cast<int>(state.range(0)));
  OursNet net{OursConfig{}};
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor a = torch::randn({1, 3, 128, 128}), b = torch::randn({1, 3, 128, 128});
  for (auto _ : state) benchmark::DoNotOptimize(net->Volumes(a, b, false));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_OursVolumes)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Hypotheses scored per second; range(0) hypotheses per call, range(1) threads. `fast`: with the
// precomputed first aggregation layer (fast_verify.h), its per-pair precomputation included.
// `aggregation` false: the ablation scoring the cosine of the raw volumes.
void ScoreBenchmark(benchmark::State& state, bool fast, bool aggregation = true) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(static_cast<int>(state.range(1)));
  OursConfig config;
  config.aggregation = aggregation;
  OursNet net{config};
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor vq = torch::randn({1, 16, 8, 8, 8}), vr = torch::randn({1, 16, 8, 8, 8});
  grop::Rng rng(1);
  const torch::Tensor rots =
      grop::learn::RotationsToTensor(grop::RandomRotations(static_cast<int>(state.range(0)), rng));
  for (auto _ : state) {
    if (fast) {
      benchmark::DoNotOptimize(grop::ours::FastVerifier(net, vq, vr).Score(rots));
    } else {
      benchmark::DoNotOptimize(net->Score(vq, vr, rots));
    }
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
void BM_OursScore(benchmark::State& state) {
  ScoreBenchmark(state, false);
}
void BM_OursFastScore(benchmark::State& state) {
  ScoreBenchmark(state, true);
}
void BM_OursRawScore(benchmark::State& state) {
  ScoreBenchmark(state, false, false);
}
void BM_OursFastRawScore(benchmark::State& state) {
  ScoreBenchmark(state, true, false);
}

BENCHMARK(BM_OursFastScore)
    ->Args({4096, 1})
    ->Args({4096, 2})
    ->Args({50000, 1})
    ->Args({50000, 2})
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_OursScore)
    ->Args({4096, 1})
    ->Args({4096, 2})
    ->Args({50000, 2})
    ->Unit(benchmark::kMillisecond);

// aggregation=false, naive (rotate + normalise + cosine) and fast.
BENCHMARK(BM_OursRawScore)->Args({50000, 1})->Args({50000, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OursFastRawScore)->Args({50000, 1})->Args({50000, 2})->Unit(benchmark::kMillisecond);

// Training throughput: one optimisation step of `grop train --method ours` (Loss with its
// hypotheses, backward, AdamW) on a batch of 8 random pairs, the shipped training sizes
// (blocks=2); `hyps` hypotheses per pair, `xfeat` the encoder (false: the CNN from scratch at
// 128 px; true: XFeat frozen at 256 px, the encoder=xfeat recipe), `scoring` the objective's
// train_scoring, 2 LibTorch threads. items_per_second = training pairs per second; the counter
// `hyps_per_pair` says what each saw.
void TimeOursTrainStep(benchmark::State& state, int hyps, bool xfeat, const char* scoring) {
  torch::manual_seed(0);
  grop::learn::SetTorchThreads(2);
  OursConfig c;
  c.blocks = 2;
  if (xfeat) {
    c.encoder = "xfeat";
    c.freeze_encoder = true;
    c.input_size = 256;
    c.enc_channels = 64;
  }
  grop::ours::OursTrainConfig t;
  t.train_hypotheses = hyps;
  t.max_gt_deg = 180;
  t.train_scoring = scoring;
  grop::ours::OursLearned model(c, t);
  grop::learn::bench::TimeTrainSteps(state, model);
  state.counters["hyps_per_pair"] = hyps;
}

// range(0) hypotheses per pair, range(1) the encoder (0: CNN, 1: frozen XFeat); the paper's
// grid-sampling path (train_scoring=grid, the default).
void BM_OursTrainStep(benchmark::State& state) {
  TimeOursTrainStep(state, static_cast<int>(state.range(0)), state.range(1) == 1, "grid");
}
BENCHMARK(BM_OursTrainStep)
    ->Args({256, 0})
    ->Args({256, 1})
    ->Args({1024, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same step with train_scoring=fast (FastTrainScores), frozen XFeat: range(0) hypotheses per
// pair, up to the paper's 9,000. The ratio to BM_OursTrainStep/N/1 is the fast path's gain.
void BM_OursTrainStepFast(benchmark::State& state) {
  TimeOursTrainStep(state, static_cast<int>(state.range(0)), true, "fast");
}
// At least 10 s of steps: at 9,000 a run of one timed step read 5.1 s against 2.9 s over 3.
BENCHMARK(BM_OursTrainStepFast)
    ->MinTime(10)
    ->Arg(256)
    ->Arg(1024)
    ->Arg(4096)
    ->Arg(9000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
