// Training-step benchmarks shared by every learned method's bench (grop_ours_bench,
// grop_learned_bench): one optimisation step as `grop train` takes it (Loss, backward, AdamW over
// the trainable parameters), on a batch of random pairs. Random inputs and weights: the step's
// cost does not depend on their values.
#pragma once

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <string>
#include <vector>

#include "grop/allocator.h"
#include "grop/learn/tensor.h"
#include "grop/learn/trainer.h"
#include "grop/random.h"
#include "grop/rotation.h"

namespace grop::learn::bench {

// `n` pairs of random crops of side `size` px with seeded uniform ground-truth rotations.
inline Batch RandomBatch(int64_t n, int size) {
  Batch b;
  b.ref = torch::randn({n, 3, size, size});
  b.qry = torch::randn({n, 3, size, size});
  Rng rng(0, "bench");
  std::vector<Mat3> gts;
  for (int64_t i = 0; i < n; ++i) {
    gts.push_back(RandomRotation(rng));
    b.pair_ids.push_back(std::to_string(i));  // (not "p" + ...: a GCC 12 false -Wstringop-overflow)
  }
  b.R_gt = RotationsToTensor(gts);
  return b;
}

// Times one training step per iteration of `state` on a batch of 8 random pairs at the model's
// input size; items_per_second = training pairs per second. The step counter advances as in
// training, so each step draws its own hypotheses. The allocator is tuned as `grop train` tunes
// it (grop::learn::Train): without it, a step's large tensors are mapped and page-faulted in
// afresh every step (perf on this project's 2-core VM: page faults the largest single item, a
// quarter of a regress step's samples). Measured December 24 without it and with it: regress
// 1.05 s against 0.15 s a step, relpose 2.03 s against 0.55 s, ours (256 hypotheses, the CNN
// encoder: BM_OursTrainStep/256/0) 2.60 s against 1.05 s: a cost `grop train` does not pay.
inline void TimeTrainSteps(benchmark::State& state, LearnedModel& model) {
  TuneAllocatorForTraining();
  model.module().train();
  std::vector<torch::Tensor> params;
  for (auto& p : model.module().parameters())
    if (p.requires_grad()) params.push_back(p);
  torch::optim::AdamW opt(params, torch::optim::AdamWOptions(3e-4));
  Batch b = RandomBatch(8, model.InputSize());
  auto step = [&] {
    opt.zero_grad();
    torch::Tensor loss = model.Loss(b);
    loss.backward();
    opt.step();
    ++b.step;
  };
  // One untimed step first: the first one faults the step's peak (gigabytes with thousands of
  // hypotheses) into the heap, which the tuned allocator then keeps. Without it a case whose
  // step exceeds the minimum time ran once, cold: BM_OursTrainStep/1024/1 read 8.3 s against
  // 2.7 s warm (December 24).
  step();
  for (auto _ : state) step();
  state.SetItemsProcessed(b.ref.size(0) * state.iterations());
}

}  // namespace grop::learn::bench
