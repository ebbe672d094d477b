// The runner's own cost per pair with the `identity` method: reading and decoding both images,
// making both crops, writing and flushing the result row (plus provenance once per run).
//
//   build/tests/grop_runner_bench --benchmark_min_time=2s
//
// Data: 200 pairs of a synthetic list with 640x480 PNG images (as LINEMOD's), written once.
//
// BM_LoadCrops is the C++ side of the Python module's loader benchmark
// (tests/python/bench_crops.py, docs/python.md): every pair's two crops through MakeViewInput, one
// thread, as the runner makes a method's input. GROP_BENCH_PAIRS=LIST.json loads that list
// instead of the synthetic one, and GROP_BENCH_DIR=DIR writes the synthetic one to DIR (kept), so
// that both sides time one list.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

#include "app/builtin_methods.h"
#include "grop/allocator.h"
#include "grop/runner.h"
#include "grop/view_loader.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

constexpr int kPairs = 200;

const PairList& List(const std::filesystem::path& dir) {
  static const PairList list = testing::WriteRunnablePairList(dir, kPairs, 3);
  return list;
}

void BM_RunnerIdentity(benchmark::State& state) {
  static testing::TempDir tmp;
  const PairList& list = List(tmp.path());
  MethodRegistry reg;
  RegisterBuiltinMethods(reg);
  const RunMethod m =
      RunMethodFromRegistry(reg, "identity", reg.MakeOptions("identity", {}, nullptr));
  RunOptions o;
  o.out = tmp / "bench.csv";
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    state.PauseTiming();
    std::filesystem::remove(o.out);
    state.ResumeTiming();
    RunPairs(list, m, o);
  }
  state.SetItemsProcessed(state.iterations() * kPairs);
  state.counters["pairs_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * kPairs), benchmark::Counter::kIsRate);
}
// The list BM_LoadCrops reads (see the header comment).
const PairList& CropList() {
  static const PairList list = [] {
    if (const char* p = std::getenv("GROP_BENCH_PAIRS"); p && *p) return ReadPairList(p);
    if (const char* d = std::getenv("GROP_BENCH_DIR"); d && *d) {
      std::filesystem::create_directories(d);
      return testing::WriteRunnablePairList(d, kPairs, 3);
    }
    static testing::TempDir tmp;
    return testing::WriteRunnablePairList(tmp.path(), kPairs, 3);
  }();
  return list;
}

void BM_LoadCrops(benchmark::State& state) {
  TuneAllocatorForThroughput();  // as the runner and the Python module do
  const PairList& list = CropList();
  const std::filesystem::path root = DatasetRoot(list);
  const int crop_size = static_cast<int>(state.range(0));
  size_t pairs = 0, bytes = 0;
  for (auto _ : state) {
    for (const Pair& p : list.pairs) {
      const ViewInput r = MakeViewInput(root, p.reference, crop_size, false);
      const ViewInput q = MakeViewInput(root, p.query, crop_size, false);
      benchmark::DoNotOptimize(r.crop.data);
      benchmark::DoNotOptimize(q.crop.data);
      bytes += r.crop.total() * r.crop.elemSize() + q.crop.total() * q.crop.elemSize();
      ++pairs;
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(pairs));
  state.SetBytesProcessed(static_cast<int64_t>(bytes));
  state.counters["pairs_per_s"] =
      benchmark::Counter(static_cast<double>(pairs), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LoadCrops)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK(BM_RunnerIdentity)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace
}  // namespace grop

BENCHMARK_MAIN();
