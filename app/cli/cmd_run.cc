// grop run --method NAME --pairs LIST --out RESULTS.csv [--set k=v ...] [--options F]
//          [--threads N] [--limit N] [--resume] [--shard I/N] [--time-limit S] [--plugin LIB ...]
#include <unistd.h>

#include <iostream>
#include <memory>
#include <thread>

#include "app/cli/commands.h"
#include "app/cli/method_setup.h"
#include "grop/error.h"
#include "grop/files.h"
#include "grop/pair_list.h"
#include "grop/runner.h"

namespace grop::cli {

namespace {

struct RunArgs {
  std::string method, pairs, out, options_file, shard = "0/1";
  std::vector<std::string> sets, plugins;
  int threads = 0;
  int64_t limit = -1;
  bool resume = false, quiet = false;
  double time_limit_s = 0.0, progress_interval_s = 10.0;
};

int RunRun(const RunArgs& a) {
  // From the first moment: a signal while plugins and the pair list are read, weights load or a
  // plugin starts is a clean stop too (RunPairs then runs no pair). A second one kills at once.
  const StopOnSignals stop_on_signals;
  MethodRegistry registry;
  FillRegistry(registry, a.plugins);
  Json file_options;
  if (!a.options_file.empty()) {
    JsonIn in(a.options_file);
    file_options = in.Parse(ReadFile(a.options_file));
    if (!file_options.is_object())
      throw UsageError(a.options_file + ": an options file must hold one JSON object");
  }
  const Options options = WithRunThreads(
      registry, a.method, registry.MakeOptions(a.method, a.sets, &file_options), a.threads);
  RunOptions ro;
  ro.out = a.out;
  ro.threads = a.threads > 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  ro.limit = a.limit;
  ro.resume = a.resume;
  ParseShard(a.shard, &ro.shard_index, &ro.shard_count);
  ro.time_limit_s = a.time_limit_s;
  ro.progress = a.quiet ? nullptr : &std::cerr;
  ro.progress_tty = ::isatty(2) == 1;
  ro.progress_interval_s = a.progress_interval_s;
  ro.Check();
  const PairList list = ReadPairList(a.pairs);
  const RunMethod method = RunMethodFromRegistry(registry, a.method, options);

  const RunSummary s = RunPairs(list, method, ro);

  const size_t done = s.already_done + s.ran;
  if (s.interrupted) {
    std::cerr << "grop run: interrupted: " << done << " of " << s.selected << " pairs in " << a.out
              << "; run again with --resume to finish\n";
    return 130;
  }
  if (!a.quiet)
    std::cerr << "grop run: " << done << " of " << s.selected << " pairs in " << a.out << " ("
              << s.ran << " run now: " << s.ok << " ok, " << s.fallback << " fallback, " << s.error
              << " error)\n";
  return 0;
}

}  // namespace

Command AddRunCommand(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* sub = app.add_subcommand(
      "run",
      "Run one method over a pair list: results CSV (one flushed row per pair) and provenance "
      "JSON beside it. Ctrl-C stops cleanly; --resume continues.");
  sub->add_option("--method", a->method, "Method name (see `grop methods`)")->required();
  sub->add_option("--pairs", a->pairs, "Pair list (grop-pairs JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", a->out, "Results CSV to write (provenance: same name, .json)")
      ->required();
  sub->add_option("--set", a->sets, "Method option key=value (repeatable; after --options)");
  sub->add_option("--options", a->options_file, "Method options as one JSON object")
      ->check(CLI::ExistingFile);
  sub->add_option("--threads", a->threads, "Worker threads (default: logical cores)");
  sub->add_option("--limit", a->limit, "Run only the first N pairs (of the shard)");
  sub->add_flag("--resume", a->resume,
                "Continue an existing results file: skip its pairs, repair a torn last line");
  sub->add_option("--shard", a->shard,
                  "Run shard I of N (0-based): the pairs whose list index is I mod N")
      ->default_str("0/1");
  sub->add_option("--time-limit", a->time_limit_s,
                  "Per-pair time limit, seconds (0 = none); a slower pair is an error row");
  sub->add_option("--plugin", a->plugins, "Load methods from a plugin library (repeatable)")
      ->check(CLI::ExistingFile);
  sub->add_flag("--quiet", a->quiet, "No progress or summary on stderr");
  sub->add_option("--progress-interval", a->progress_interval_s,
                  "Seconds between progress lines when stderr is not a terminal");
  return {sub, [a] { return RunRun(*a); }};
}

}  // namespace grop::cli
