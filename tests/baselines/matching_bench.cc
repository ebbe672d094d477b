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
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include "baselines/dense.h"
#include "baselines/register.h"
#include "baselines/sparse.h"
#include "rendered_views.h"

namespace grop::baselines {
namespace {

// Procedural test object 4 (rendered_views.h) seen at two poses 20 degrees apart, the first scene
// of the image test (matching_test.cc) on which both methods are within 5 degrees.
PairInput MakePair() {
  const testing::RenderedObject object(4);
  Mat3 K = Mat3::Identity();
  K(0, 0) = K(1, 1) = 380;
  K(0, 2) = K(1, 2) = 127.5;
  const Mat3 R_ref = RotX(-0.5) * RotY(0.4);
  const Mat3 R_query = testing::AxisAngleDeg(Vec3(0.3, 1.0, 0.2), 20.0) * R_ref;
  PairInput p;
  p.pair_id = "bench";
  p.reference.K_crop = p.query.K_crop = K;
  p.reference.crop = object.View(K, R_ref, Vec3(0, 0, 2.0), 256);
  p.query.crop = object.View(K, R_query, Vec3(0, 0, 2.0), 256);
  return p;
}

const PairInput& Pair() {
  static const PairInput pair = MakePair();
  return pair;
}

std::unique_ptr<Method> Make(const std::string& name) {
  for (auto& [info, factory] : FeatureMatchingMethods())
    if (info.name == name) return factory(Options(info.name, info.options));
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
BENCHMARK_CAPTURE(BM_Predict, sparse, std::string("sparse"))
    ->Threads(1)
    ->Threads(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Predict, dense, std::string("dense"))
    ->Threads(1)
    ->Threads(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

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
BENCHMARK_CAPTURE(BM_SparseStage, sparse_extract, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SparseStage, sparse_match, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SparseStage, sparse_estimate, 2)->Unit(benchmark::kMillisecond);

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
BENCHMARK_CAPTURE(BM_DenseStage, dense_extract, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DenseStage, dense_match_and_refine, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DenseStage, dense_estimate, 2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace grop::baselines

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
