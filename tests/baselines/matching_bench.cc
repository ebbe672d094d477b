// Speed of the feature-matching baselines at 256 x 256 (Google Benchmark).
//
//   BM_Predict/<method>/threads:N  whole Predict calls, one Method instance per thread, as the
//                                  runner uses them; items_per_second = pairs per second.
//   BM_Stage/<method>/<stage>      one stage on one thread: extract (features of both crops),
//                                  match (sparse: nearest neighbours; dense: coarse matching and
//                                  refinement), estimate (essential matrix, pose, refinement).
//
// OpenCV's own thread pool is switched off (cv::setNumThreads(1)) so that N threads means N
// cores, as with the runner's one instance per worker.
//
// Every case runs twice: first "Default/..." with glibc's default allocator settings, then, after
// grop::TuneAllocatorForThroughput() (what `grop run` does before the first pair, runner.cc),
// "Tuned/..."; the ratios are printed at the end. With the defaults, SIFT's float pyramid (the
// doubled first octave of a 256-pixel crop is 512 x 512) is returned to the kernel after every
// image and page-faulted back in on the next.
//
//   build/tests/grop_matching_bench [--benchmark_filter=REGEX]   (REGEX applies to both phases)
#include <benchmark/benchmark.h>

#include "bench_ratio_reporter.h"

#include <cstdio>
#include <map>
#include <opencv2/core/utility.hpp>

#include "baselines/dense.h"
#include "baselines/register.h"
#include "baselines/sparse.h"
#include "grop/allocator.h"
#include "rendered_views.h"

namespace grop::baselines {
namespace {

// Procedural test object 4 (rendered_views.h) seen at two poses 20 degrees apart, the first scene
// of the image test (matching_test.cc) on which both methods are within 5 degrees.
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

// "dense-upright" is `dense` with quarter_turns=false (one query orientation instead of four),
// the baseline of the quarter-turn search's cost.
std::unique_ptr<Method> Make(const std::string& label) {
  const std::string name = label == "dense-upright" ? "dense" : label;
  for (auto& [info, factory] : FeatureMatchingMethods()) {
    if (info.name != name) continue;
    Options options(info.name, info.options);
    if (label == "dense-upright") options.Set("quarter_turns", false);
    return factory(options);
  }
  return nullptr;
}

void BM_Predict(benchmark::State& state, const std::string& name) {
  const PairInput& pair = Pair();
  auto method = Make(name);
  for (auto _ : state) {
    Prediction p = method->Predict(pair);
    if (p.status != Status::kOk) {
      state.SkipWithError(p.message.c_str());
      break;
    }
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
}

RelativePoseOptions PoseOptions(const std::string& name) {
  for (auto& [info, factory] : FeatureMatchingMethods())
    if (info.name == name) return RelativePoseOptionsFrom(Options(info.name, info.options));
  return {};
}

void BM_SparseStage(benchmark::State& state, int stage) {
  const PairInput& pair = Pair();
  SparseMatcher m{SparseOptions()};
  const RelativePoseOptions po = PoseOptions("sparse");
  const auto fr = m.Extract(pair.reference.crop), fq = m.Extract(pair.query.crop);
  const Correspondences c = m.Correspond(pair.reference.crop, pair.query.crop);
  for (auto _ : state) {
    if (stage == 0) {
      benchmark::DoNotOptimize(m.Extract(pair.reference.crop));
      benchmark::DoNotOptimize(m.Extract(pair.query.crop));
    } else if (stage == 1) {
      benchmark::DoNotOptimize(m.Match(fr, fq));
    } else {
      benchmark::DoNotOptimize(EstimateRelativePose(c.ref, c.query, pair.reference.K_crop,
                                                    pair.query.K_crop, po, pair.pair_id));
    }
  }
}

void BM_DenseStage(benchmark::State& state, int stage) {
  const PairInput& pair = Pair();
  DenseMatcher m{DenseOptions()};
  const RelativePoseOptions po = PoseOptions("dense");
  const auto gr = m.Extract(pair.reference.crop), gq = m.Extract(pair.query.crop);
  const Correspondences c = m.Correspond(pair.reference.crop, pair.query.crop);
  std::vector<cv::Point2d> a, b;
  for (auto _ : state) {
    if (stage == 0) {
      benchmark::DoNotOptimize(m.Extract(pair.reference.crop));
      benchmark::DoNotOptimize(m.Extract(pair.query.crop));
    } else if (stage == 1) {
      m.Refine(gr, gq, m.MatchCoarse(gr, gq), &a, &b);
      benchmark::DoNotOptimize(a);
    } else {
      benchmark::DoNotOptimize(EstimateRelativePose(c.ref, c.query, pair.reference.K_crop,
                                                    pair.query.K_crop, po, pair.pair_id));
    }
  }
}

void Register(const std::string& phase) {
  for (const std::string method : {"sparse", "dense", "dense-upright"})
    benchmark::RegisterBenchmark((phase + "/BM_Predict/" + method).c_str(), BM_Predict, method)
        ->Threads(1)
        ->Threads(2)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  const char* sparse[] = {"sparse_extract", "sparse_match", "sparse_estimate"};
  const char* dense[] = {"dense_extract", "dense_match_and_refine", "dense_estimate"};
  for (int stage = 0; stage < 3; ++stage) {
    benchmark::RegisterBenchmark((phase + "/BM_SparseStage/" + sparse[stage]).c_str(),
                                 BM_SparseStage, stage)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((phase + "/BM_DenseStage/" + dense[stage]).c_str(), BM_DenseStage,
                                 stage)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace
}  // namespace grop::baselines

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  grop::testing::RatioReporter reporter;
  grop::baselines::Register("Default");
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::ClearRegisteredBenchmarks();
  grop::TuneAllocatorForThroughput();
  grop::baselines::Register("Tuned");
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintRatios("per pair");
  benchmark::Shutdown();
  return 0;
}
