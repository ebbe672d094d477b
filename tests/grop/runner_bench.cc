// The runner's own cost per pair with the `identity` method: reading and decoding both images,
// making both crops, writing and flushing the result row (plus provenance once per run).
//
//   build/tests/grop_runner_bench --benchmark_min_time=2s
//
// Data: 200 pairs of a synthetic list with 640x480 PNG images (as LINEMOD's), written once.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "app/builtin_methods.h"
#include "grop/runner.h"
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
BENCHMARK(BM_RunnerIdentity)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace
}  // namespace grop

BENCHMARK_MAIN();
