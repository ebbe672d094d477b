// grop sweep SPEC.json [--plan]
#include <iomanip>
#include <iostream>
#include <memory>

#include "grop/cli/commands.h"
#include "reports/sweep.h"

namespace grop::cli {

namespace {
struct SweepArgs {
  std::string spec;
  bool plan = false;
};

// The seam: runs one (method, options, list) into job.results, resuming a partial file. Empty
// until `grop run` (issue 5) lands; it then calls the runner with job.method.name,
// job.method.options, job.pairs, job.results and `run` (threads, seed, ...).
reports::RunOneFn RunOne() {
  return {};
}

int RunSweepCommand(const SweepArgs& a) {
  const reports::SweepSpec spec = reports::ReadSweepSpec(a.spec);
  if (a.plan) {
    const auto jobs = reports::PlanSweep(spec);
    int done = 0;
    for (const auto& j : jobs) {
      done += j.state == reports::JobState::kDone;
      std::cout << std::left << std::setw(8) << reports::JobStateName(j.state) << " "
                << j.method.name << (j.method.variant.empty() ? "" : " [" + j.method.variant + "]")
                << " on " << j.pairs_name << " -> " << j.results.string()
                << (j.why.empty() ? "" : " (" + j.why + ")") << "\n";
    }
    std::cout << done << " of " << jobs.size() << " jobs done\n";
    return 0;
  }
  const auto summary = reports::RunSweep(spec, RunOne());
  std::cout << spec.name << ": " << summary.done_before << " jobs already done, " << summary.ran
            << " run; report in " << (spec.out / "report").string() << "\n";
  return 0;
}
}  // namespace

Command AddSweepCommand(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* sub = app.add_subcommand(
      "sweep",
      "Run a grid of methods, option variants and pair lists (skipping results that exist with "
      "the same options and list hash), then write one report.");
  sub->add_option("spec", args->spec, "Sweep spec (grop-sweep JSON; see sweeps/)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_flag("--plan", args->plan,
                "Print each job's state (done, missing, partial, stale) only");
  return {sub, [args] { return RunSweepCommand(*args); }};
}

}  // namespace grop::cli
