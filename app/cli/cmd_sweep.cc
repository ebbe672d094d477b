// grop sweep SPEC.json [--plan]
#include <iomanip>
#include <iostream>
#include <memory>
#include <thread>

#include "app/cli/commands.h"
#include "app/cli/method_setup.h"
#include "grop/error.h"
#include "grop/pair_list.h"
#include "grop/runner.h"
#include "reports/sweep.h"

namespace grop::cli {

namespace {
struct SweepArgs {
  std::string spec;
  bool plan = false;
};

// Runs one (method, options, list) into job.results with the same runner as `grop run`,
// resuming a partial file. The spec's `run` object may set `threads` (default: all cores) and
// `time_limit_s`.
reports::RunOneFn RunOne(std::shared_ptr<MethodRegistry> registry) {
  return [registry](const reports::SweepJob& job, const Json& run) {
    // Stopped between two jobs: the next one is not started (no files for it).
    if (StopRequested())
      throw reports::SweepInterrupted("interrupted before " + reports::JobName(job) +
                                      "; run the sweep again to continue");
    const PairList list = ReadPairList(job.pairs);
    const Json options = job.method.options;
    const Options o = WithRunThreads(*registry, job.method.name,
                                     registry->MakeOptions(job.method.name, {}, &options),
                                     run.value("threads", 0));
    RunOptions ro;
    ro.out = job.results;
    ro.resume = true;
    ro.threads =
        run.value("threads", static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
    ro.time_limit_s = run.value("time_limit_s", 0.0);
    ro.progress = &std::cerr;
    std::cerr << "sweep: " << reports::JobName(job) << "\n";
    const RunSummary s = RunPairs(list, RunMethodFromRegistry(*registry, job.method.name, o), ro);
    if (s.interrupted || StopRequested())
      throw reports::SweepInterrupted("interrupted in " + reports::JobName(job) + " (" +
                                      job.results.string() + "); run the sweep again to continue");
  };
}

int RunSweepCommand(const SweepArgs& a) {
  const reports::SweepSpec spec = reports::ReadSweepSpec(a.spec);
  if (a.plan) {
    UnblockStopSignals();  // only reads: a signal may end it as it ends any reader
    const auto jobs = reports::PlanSweep(spec);
    int done = 0;
    for (const auto& j : jobs) {
      done += j.state == reports::JobState::kDone;
      std::cout << std::left << std::setw(8) << reports::JobStateName(j.state) << " "
                << reports::JobName(j) << " -> " << j.results.string()
                << (j.why.empty() ? "" : " (" + j.why + ")") << "\n";
    }
    std::cout << done << " of " << jobs.size() << " jobs done\n";
    return 0;
  }
  // Ctrl-C or SIGTERM stops the job that runs as `grop run` does (its finished rows kept, its
  // provenance "interrupted") and starts no other; running the sweep again resumes it.
  const StopOnSignals stop_on_signals;
  reports::SweepSummary summary;
  try {
    auto registry = std::make_shared<MethodRegistry>();
    FillRegistry(*registry, {});
    // The report fills the options older results lack, as `grop report` does.
    summary = reports::RunSweep(spec, RunOne(registry), OptionDefaults(*registry));
  } catch (const reports::SweepInterrupted& e) {
    std::cerr << "grop sweep: " << OneLine(e.what()) << "\n";
    return 130;
  }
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
