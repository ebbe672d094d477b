// grop report --results A.csv B.csv ... --out DIR [--pairs LIST ...] [--seed N] [--bootstrap N]
#include <iostream>
#include <memory>

#include "app/cli/commands.h"
#include "app/cli/method_setup.h"
#include "reports/inputs.h"
#include "reports/report.h"

namespace grop::cli {

namespace {
struct ReportArgs {
  std::vector<std::string> results, pairs;
  std::string out;
  uint64_t seed = 1;
  int bootstrap = 1000;
  bool no_plots = false;
};

int RunReport(const ReportArgs& a) {
  std::vector<std::filesystem::path> results(a.results.begin(), a.results.end());
  std::vector<std::filesystem::path> pairs(a.pairs.begin(), a.pairs.end());
  reports::ReportOptions options;
  options.seed = a.seed;
  options.bootstrap = a.bootstrap;
  options.plots = !a.no_plots;
  options.Check();
  // Results made before a method gained an option take its default (asked only for such files;
  // a LibTorch method's options load its module).
  MethodRegistry registry;
  FillRegistry(registry, {});
  reports::Inputs inputs = reports::LoadInputs(results, pairs, OptionDefaults(registry));
  const reports::Report report = reports::BuildReport(std::move(inputs), options);
  for (const auto& w : report.inputs.warnings) std::cerr << "grop: warning: " << w << "\n";
  const auto written = reports::WriteReport(report, a.out);
  std::cout << "wrote " << written.size() << " files to " << a.out << " (open "
            << (std::filesystem::path(a.out) / "index.html").string() << ")\n";
  return 0;
}
}  // namespace

Command AddReportCommand(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* sub = app.add_subcommand(
      "report",
      "Leaderboards (CSV, Markdown, LaTeX) with bootstrap intervals, paired significance tests, "
      "robustness curves (gnuplot SVG and PNG) and a self-contained index.html from results "
      "files.");
  sub->add_option("--results", args->results,
                  "Results CSVs (each with its provenance JSON beside it)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", args->out, "Output folder (created if missing)")->required();
  sub->add_option("--pairs", args->pairs,
                  "Pair lists, matched to results by sha256 (default: each provenance's "
                  "pairs.path)")
      ->check(CLI::ExistingFile);
  sub->add_option("--seed", args->seed, "Bootstrap seed")->capture_default_str();
  sub->add_option("--bootstrap", args->bootstrap, "Bootstrap resamples")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("--no-plots", args->no_plots, "Do not run gnuplot (tables and curve data only)");
  return {sub, [args] { return RunReport(*args); }};
}

}  // namespace grop::cli
