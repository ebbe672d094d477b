// A Google Benchmark reporter for benchmarks registered twice, under "Default/..." and then
// "Tuned/..." (the same work before and after grop::TuneAllocatorForThroughput()): it prints the
// console report and then, per benchmark, the Default / Tuned time ratio measured in the same
// run. Single runs, or the median of --benchmark_repetitions. Used by the renderer and matching
// benchmarks.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace grop::testing {

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs)
      if (!r.error_occurred && (r.aggregate_name.empty() || r.aggregate_name == "median"))
        ms_[r.run_name.str()] = r.GetAdjustedRealTime();
  }
  void PrintRatios(const char* what) const {
    std::printf("\nDefault / Tuned time (%s, allocator tuning speed-up, same run):\n", what);
    for (const auto& [name, t] : ms_) {
      if (name.rfind("Tuned/", 0) != 0) continue;
      const auto d = ms_.find("Default/" + name.substr(6));
      if (d == ms_.end()) continue;
      std::printf("  %-44s %6.2fx\n", name.substr(6).c_str(), d->second / t);
    }
  }

 private:
  std::map<std::string, double> ms_;
};

}  // namespace grop::testing
