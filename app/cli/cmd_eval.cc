// grop eval --pairs P --results R [--json] [--present-only]
#include <iostream>
#include <memory>

#include "app/cli/commands.h"
#include "grop/eval.h"
#include "grop/pair_list.h"
#include "grop/results.h"

namespace grop::cli {

namespace {
struct EvalArgs {
  std::string pairs, results;
  bool json = false;
  bool present_only = false;
};

int RunEval(const EvalArgs& a) {
  const PairList list = ReadPairList(a.pairs);
  const EvalReport report = EvaluateResultsFile(list, a.results, a.present_only);
  for (const auto& w : report.warnings) std::cerr << "grop: warning: " << w << "\n";
  if (a.json)
    // Replacing invalid UTF-8 (a foreign tool's or a plugin's message in the results CSV), which
    // JSON cannot hold, rather than failing on it.
    std::cout << EvalReportToJson(report).dump(2, ' ', false, Json::error_handler_t::replace)
              << "\n";
  else
    std::cout << FormatEvalReport(report);
  return 0;
}
}  // namespace

Command AddEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* sub = app.add_subcommand(
      "eval",
      "Score a results file against its pair list: mean and median angular error, Acc@15, Acc@30 "
      "(strictly below), per object and overall (averaged as the list says).");
  sub->add_option("--pairs", args->pairs, "Pair list (grop-pairs JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--results", args->results, "Results CSV (with its provenance JSON beside it)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_flag("--json", args->json, "Print one JSON object instead of a table");
  sub->add_flag("--present-only", args->present_only,
                "Score only the pairs that have a row (a partial run, a shard); by default a "
                "missing pair counts as a failure");
  return {sub, [args] { return RunEval(*args); }};
}

}  // namespace grop::cli
