// Speed of `zsp` at 256 x 256 (Google Benchmark), as `grop run` uses it: one method instance per
// thread, one LibTorch thread each (its `threads` default), the allocator tuned as the runner does.
//
//   BM_Predict/zsp/threads:N          whole Predict calls (XFeat on the reference and the 4 query
//                                     turns, cyclical matching, lifting, RANSAC); items_per_second
//                                     = pairs per second.
//   BM_Predict/zsp-upright/threads:N  turns=1: the cost of the turns.
//   BM_Geometry                       cyclical matching of 1,500 x 1,500 cells of 64-d descriptors
//                                     and the rigid RANSAC on the top 50 (no network).
//
//   build/tests/grop_zsp_bench [--benchmark_filter=REGEX]
#include <benchmark/benchmark.h>

#include <torch/torch.h>

#include <random>

#include "baselines/zsp.h"
#include "grop/allocator.h"
#include "grop/learn/tensor.h"
#include "rendered_views.h"

namespace grop::baselines {
namespace {

// Procedural test object 4 (rendered_views.h) at two poses 20 degrees apart with the renderer's
// depth, as the other matchers' benchmarks measure them.
const PairInput& Pair() {
  static const PairInput pair = [] {
    const testing::RenderedObject object(4);
    return testing::MakeRenderedDepthScene(object, "bench", 20.0, Vec3(0.3, 1.0, 0.2), 0.0,
                                           testing::CropK(380, 127.5, 127.5))
        .pair;
  }();
  return pair;
}

void BM_Predict(benchmark::State& state, bool upright) {
  const MethodInfo info = ZspMethodInfo();
  Options o(info.name, info.options);
  if (upright) o.Set("turns", 1);
  auto method = CreateZspMethod(o);
  for (auto _ : state) {
    Prediction p = method->Predict(Pair());
    if (p.status != Status::kOk) {
      state.SkipWithError(p.message.c_str());
      break;
    }
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_Geometry(benchmark::State& state) {
  std::mt19937 gen(1);
  std::normal_distribution<float> n(0, 1);
  auto set = [&] {
    DescriptorSet s;
    s.descriptors.create(1500, 64, CV_32F);
    for (int i = 0; i < 1500; ++i) {
      for (int j = 0; j < 64; ++j) s.descriptors.at<float>(i, j) = n(gen);
      cv::normalize(s.descriptors.row(i), s.descriptors.row(i));
      s.xy.emplace_back(i % 40, i / 40);
    }
    return s;
  };
  const DescriptorSet a = set(), b = set();
  std::vector<Vec3> src, dst;
  for (int i = 0; i < 50; ++i) {
    src.emplace_back(0.01 * (i % 7), 0.02 * (i % 5), 2.0 + 0.01 * i);
    dst.push_back(src.back() + Vec3(0.1, 0, 0));
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(CyclicalDistanceMatches(a, b, 50));
    benchmark::DoNotOptimize(RigidRansac(src, dst, {}, 3));
  }
  state.SetItemsProcessed(state.iterations());
}

void Register() {
  TuneAllocatorForThroughput();
  grop::learn::SetTorchThreads(1);
  Pair();  // render before any timing, on the main thread
  for (bool upright : {false, true})
    for (int t : {1, 2})
      benchmark::RegisterBenchmark(upright ? "BM_Predict/zsp-upright" : "BM_Predict/zsp",
                                   BM_Predict, upright)
          ->Threads(t)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Geometry", BM_Geometry)->Unit(benchmark::kMillisecond);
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
