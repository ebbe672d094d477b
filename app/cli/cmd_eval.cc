// grop eval --pairs P --results R [--json] [--present-only]
#include <iostream>
#include <memory>
#include <unordered_set>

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
  std::vector<std::string> warnings;
  if (auto prov = ReadProvenance(a.results)) {
    CheckProvenanceMatches(*prov, list, ProvenancePath(a.results).string());
  } else {
    warnings.push_back(a.results + ": no provenance file (" + ProvenancePath(a.results).string() +
                       ") beside it; accepted without checking which pair list it was made on");
  }
  const ResultsFile results = ReadResults(a.results);
  if (results.truncated_tail_bytes)
    warnings.push_back(a.results + ": the last line is incomplete (" +
                       std::to_string(results.truncated_tail_bytes) +
                       " bytes; a run killed mid-write?) and was ignored");
  // --present-only: the pairs without a row (a run still going, one shard) are left out of the
  // figures instead of counted as failures (PROTOCOL.md's rule, the default), and the report says
  // so: such figures are not a list's result and not comparable with a complete run's.
  PairList scored = list;
  if (a.present_only) {
    std::unordered_set<std::string> present;
    for (const auto& r : results.rows) present.insert(r.pair_id);
    std::erase_if(scored.pairs, [&](const Pair& p) { return !present.count(p.id); });
    scored.Reindex();
    warnings.push_back("--present-only: scored the " + std::to_string(scored.pairs.size()) +
                       " of " + std::to_string(list.pairs.size()) +
                       " pairs that have a row; the others are left out, not counted as failures");
  }
  EvalReport report = Evaluate(scored, results, a.results);
  report.warnings = warnings;
  for (const auto& w : warnings) std::cerr << "grop: warning: " << w << "\n";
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
