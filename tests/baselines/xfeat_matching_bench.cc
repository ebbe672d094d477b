// Speed of the pretrained-network baselines at 256 x 256 (Google Benchmark), as `grop run` uses
// them: one method instance per thread, one LibTorch thread each (their `threads` default), the
// allocator tuned as the runner does (grop::TuneAllocatorForThroughput).
//
//   BM_Predict/<method>/threads:N  whole Predict calls; items_per_second = pairs per second.
//   BM_Predict/<method>-upright    turns=1 (the query upright only): the baseline of the turns'
//                                  cost (the default, 4 turns, puts 5 crops through XFeat).
//
//   build/tests/grop_xfeat_matching_bench [--benchmark_filter=REGEX]
#include <benchmark/benchmark.h>

#include <torch/torch.h>

#include "baselines/xfeat_matching.h"
#include "grop/allocator.h"
#include "grop/learn/tensor.h"
#include "rendered_views.h"

namespace grop::baselines {
namespace {

// Procedural test object 4 (rendered_views.h) at two poses 20 degrees apart, as
// matching_bench.cc measures `sparse` and `dense`.
PairInput MakePair() {
  const testing::RenderedObject object(4);
  return testing::MakeRenderedScene(object, "bench", 20.0, Vec3(0.3, 1.0, 0.2), 0.0,
                                    testing::CropK(380, 127.5, 127.5))
      .pair;
}

const PairInput& Pair() {
  static const PairInput pair = MakePair();
  return pair;
}

void BM_Predict(benchmark::State& state, const std::string& label) {
  const bool upright = label.size() > 8 && label.substr(label.size() - 8) == "-upright";
  const std::string mode = label.rfind("xfeat-dense", 0) == 0 ? "dense" : "lighterglue";
  const MethodInfo info = mode == "dense" ? XFeatDenseMethodInfo() : XFeatLgMethodInfo();
  Options o(info.name, info.options);
  if (upright) o.Set("turns", 1);
  XFeatMatchMethod method(o, mode);
  for (auto _ : state) {
    Prediction p = method.Predict(Pair());
    if (p.status != Status::kOk) {
      state.SkipWithError(p.message.c_str());
      break;
    }
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
}

void Register() {
  TuneAllocatorForThroughput();
  grop::learn::SetTorchThreads(1);
  Pair();  // render before any timing, on the main thread
  for (const char* m : {"xfeat-lg", "xfeat-lg-upright", "xfeat-dense", "xfeat-dense-upright"})
    for (int t : {1, 2})
      benchmark::RegisterBenchmark(("BM_Predict/" + std::string(m)).c_str(), BM_Predict,
                                   std::string(m))
          ->Threads(t)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
}

}  // namespace
}  // namespace grop::baselines

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  grop::baselines::Register();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
