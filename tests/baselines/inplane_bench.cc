// Speed of the `inplane` search at 256 x 256 crops (Google Benchmark).
//
//   BM_Predict/inplane[-SETTINGS]/threads:N  whole Predict calls, one Method instance per thread,
//                                            as the runner uses them; items_per_second = pairs
//                                            per second.
//   BM_Prepare                               both crops to the working resolution (grey,
//                                            gradients, content mask), one thread.
//   BM_Similarity                            one angle's warp and sums, one thread.
//
// OpenCV's own thread pool is switched off (cv::setNumThreads(1)) so that N threads means N
// cores, as with the runner's one instance per worker. The pair: procedural test object 2
// without fine detail (GROP-Synth's own textures) and the same view turned in-plane by 135
// degrees, cropped as the runner crops a list's views (inplane_test.cc).
//
//   build/tests/grop_inplane_bench [--benchmark_filter=REGEX]
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "baselines/inplane.h"
#include "grop/allocator.h"
#include "grop/crop.h"
#include "grop/view_loader.h"
#include "rendered_views.h"

namespace grop::baselines {
namespace {

ViewInput CropOf(const cv::Mat& image, const Mat3& K) {
  std::vector<cv::Mat> ch;
  cv::split(image, ch);
  const auto box = MaskBoundingBox((ch[0] | ch[1] | ch[2]) > 0);
  const CropTransform t = CropTransform::FromBox(SquareBox(*box, image.cols, image.rows), 256);
  ViewInput v;
  v.crop = CropImage(image, t);
  v.K_crop = t.CropK(K);
  return v;
}

PairInput MakePair() {
  const testing::RenderedObject object(2, /*fine_detail=*/false);
  Mat3 K = Mat3::Identity();
  K(0, 0) = K(1, 1) = 280;
  K(0, 2) = K(1, 2) = 127.5;
  const cv::Mat image = object.View(K, RotX(-0.5) * RotY(0.4), Vec3(0, 0, 2.0), 256);
  PairInput p;
  p.pair_id = "bench";
  p.reference = CropOf(image, K);
  p.query = CropOf(RotateInplane(image, K, 135.0, cv::INTER_LINEAR), K);
  return p;
}

const PairInput& Pair() {
  static const PairInput pair = MakePair();
  return pair;
}

Options MakeOptions(const std::vector<std::string>& settings) {
  const MethodInfo info = InplaneMethodInfo();
  Options options(info.name, info.options);
  for (const auto& kv : settings) options.SetFromString(kv);
  return options;
}

void BM_Predict(benchmark::State& state, std::vector<std::string> settings) {
  const PairInput& pair = Pair();
  InplaneMethod method(MakeOptions(settings));
  for (auto _ : state) {
    Prediction p = method.Predict(pair);
    if (p.status != Status::kOk) {
      state.SkipWithError(p.message.c_str());
      break;
    }
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_Prepare(benchmark::State& state) {
  const PairInput& pair = Pair();
  const InplaneSearch search{InplaneOptions()};
  for (auto _ : state) {
    benchmark::DoNotOptimize(search.Prepare(pair.reference.crop, pair.reference.K_crop));
    benchmark::DoNotOptimize(search.Prepare(pair.query.crop, pair.query.K_crop));
  }
}

void BM_Similarity(benchmark::State& state) {
  const PairInput& pair = Pair();
  const InplaneSearch search{InplaneOptions()};
  const auto ref = search.Prepare(pair.reference.crop, pair.reference.K_crop);
  const auto query = search.Prepare(pair.query.crop, pair.query.K_crop);
  double deg = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(search.Similarity(ref, query, deg));
    deg += 5.0;
  }
}

void Register() {
  const std::pair<const char*, std::vector<std::string>> variants[] = {
      {"inplane", {}}, {"inplane-size96", {"size=96"}}};
  for (const auto& [label, settings] : variants)
    benchmark::RegisterBenchmark((std::string("BM_Predict/") + label).c_str(), BM_Predict, settings)
        ->Threads(1)
        ->Threads(2)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Prepare", BM_Prepare)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_Similarity", BM_Similarity)->Unit(benchmark::kMicrosecond);
}

}  // namespace
}  // namespace grop::baselines

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  grop::TuneAllocatorForThroughput();  // as `grop run` does before the first pair
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  grop::baselines::Register();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
