#include "grop/eval.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <sstream>
#include <unordered_set>
#include <utility>

#include "grop/error.h"

namespace grop {

namespace {

Metrics AverageOf(const std::map<std::string, Metrics>& per_object) {
  Metrics m;
  if (per_object.empty()) return MetricsOf({});
  double mean = 0, median = 0, a15 = 0, a30 = 0, time = 0;
  int timed = 0;
  for (const auto& [name, o] : per_object) {
    m.n += o.n;
    m.failures += o.failures;
    m.fallbacks += o.fallbacks;
    mean += o.mean_err_deg;
    median += o.median_err_deg;
    a15 += o.acc15_pct;
    a30 += o.acc30_pct;
    if (std::isfinite(o.mean_time_s)) {
      time += o.mean_time_s * o.n;
      timed += o.n;
    }
  }
  const double k = static_cast<double>(per_object.size());
  m.mean_err_deg = mean / k;
  m.median_err_deg = median / k;
  m.acc15_pct = a15 / k;
  m.acc30_pct = a30 / k;
  m.mean_time_s = timed ? time / timed : std::nan("");
  return m;
}

Metrics MetricsOfOutcomes(const std::vector<const PairOutcome*>& outs) {
  std::vector<double> errs;
  errs.reserve(outs.size());
  double time = 0;
  int timed = 0, failures = 0, fallbacks = 0;
  for (const auto* o : outs) {
    errs.push_back(o->err_deg);
    failures += o->failure;
    fallbacks += o->fallback;
    if (std::isfinite(o->time_s)) {
      time += o->time_s;
      ++timed;
    }
  }
  Metrics m = MetricsOf(errs);
  m.failures = failures;
  m.fallbacks = fallbacks;
  m.mean_time_s = timed ? time / timed : std::nan("");
  return m;
}

Json MetricsToJson(const Metrics& m) {
  return {{"n", m.n},
          {"failures", m.failures},
          {"fallbacks", m.fallbacks},
          {"mean_err_deg", NumberOrNull(m.mean_err_deg)},
          {"median_err_deg", NumberOrNull(m.median_err_deg)},
          {"acc15_pct", NumberOrNull(m.acc15_pct)},
          {"acc30_pct", NumberOrNull(m.acc30_pct)},
          {"mean_time_s", NumberOrNull(m.mean_time_s)}};
}

}  // namespace

double Median(std::vector<double> v) {
  const size_t n = v.size();
  if (n == 0) return std::nan("");
  for (double x : v)
    if (!std::isfinite(x)) return std::nan("");
  const auto mid = v.begin() + n / 2;
  std::nth_element(v.begin(), mid, v.end());
  if (n % 2) return *mid;
  return 0.5 * (*std::max_element(v.begin(), mid) + *mid);  // the two middle values' mean
}

Metrics MetricsOf(const std::vector<double>& errors_deg) {
  Metrics m;
  m.n = static_cast<int>(errors_deg.size());
  if (errors_deg.empty()) {
    m.mean_err_deg = m.median_err_deg = m.acc15_pct = m.acc30_pct = std::nan("");
    m.mean_time_s = std::nan("");
    return m;
  }
  std::vector<double> e = errors_deg;
  std::sort(e.begin(), e.end());
  const size_t n = e.size();
  m.mean_err_deg = std::accumulate(e.begin(), e.end(), 0.0) / n;
  const auto below = [&](double t) {
    return 100.0 * (std::lower_bound(e.begin(), e.end(), t) - e.begin()) / n;
  };
  m.acc15_pct = below(15.0);
  m.acc30_pct = below(30.0);
  m.median_err_deg = Median(std::move(e));  // last: e is not needed after it, so not copied
  m.mean_time_s = std::nan("");
  return m;
}

EvalReport Evaluate(const PairList& list, const ResultsFile& results,
                    const std::string& results_file) {
  EvalReport r;
  r.pairs_name = list.name;
  r.pairs_sha256 = list.sha256;
  r.averaging = list.averaging;

  std::vector<const ResultRow*> by_pair(list.pairs.size(), nullptr);
  for (const auto& row : results.rows) {
    const int i = list.IndexOf(row.pair_id);
    const std::string where = "line " + std::to_string(row.line) + ", column pair_id";
    if (i < 0)
      throw FormatError(
          results_file, where,
          "pair " + Quoted(row.pair_id) + " is not in pair list " + Quoted(list.name));
    if (by_pair[i])
      throw FormatError(results_file, where,
                        "pair " + Quoted(row.pair_id) + " appears twice (also line " +
                            std::to_string(by_pair[i]->line) + ")");
    by_pair[i] = &row;
  }

  r.outcomes.reserve(list.pairs.size());
  for (size_t i = 0; i < list.pairs.size(); ++i) {
    const Pair& p = list.pairs[i];
    const ResultRow* row = by_pair[i];
    PairOutcome o;
    o.pair_id = p.id;
    o.object = p.object;
    o.gt_angle_deg = p.angle_deg;
    o.time_s = row ? row->time_s : std::nan("");
    Mat3 pred = Mat3::Identity();
    if (!row) {
      o.failure = true;
      o.problem = "no prediction";
      ++r.missing;
    } else if (row->status == Status::kError) {
      o.failure = true;
      o.problem = row->message.empty() ? "status=error" : "status=error: " + row->message;
    } else if (!row->R) {
      o.failure = true;
      o.problem = "line " + std::to_string(row->line) + ": " + row->R_problem;
    } else {
      pred = *row->R;
      o.fallback = row->status == Status::kFallback;
    }
    o.err_deg = GeodesicAngleDeg(pred, p.R_gt);
    r.outcomes.push_back(std::move(o));
  }

  std::map<std::string, std::vector<const PairOutcome*>> groups;
  std::vector<const PairOutcome*> all;
  for (const auto& o : r.outcomes) {
    groups[o.object].push_back(&o);
    all.push_back(&o);
  }
  for (const auto& [name, outs] : groups) r.per_object[name] = MetricsOfOutcomes(outs);
  r.overall =
      list.averaging == Averaging::kPerObject ? AverageOf(r.per_object) : MetricsOfOutcomes(all);
  return r;
}

EvalReport EvaluateResultsFile(const PairList& list, const std::string& results_file,
                               bool present_only) {
  std::vector<std::string> warnings;
  if (auto prov = ReadProvenance(results_file)) {
    CheckProvenanceMatches(*prov, list, ProvenancePath(results_file).string());
  } else {
    warnings.push_back(results_file + ": no provenance file (" +
                       ProvenancePath(results_file).string() +
                       ") beside it; accepted without checking which pair list it was made on");
  }
  const ResultsFile results = ReadResults(results_file);
  if (results.truncated_tail_bytes)
    warnings.push_back(results_file + ": the last line is incomplete (" +
                       std::to_string(results.truncated_tail_bytes) +
                       " bytes; a run killed mid-write?) and was ignored");
  EvalReport report = EvaluatePresent(list, results, results_file, present_only);
  warnings.insert(warnings.end(), report.warnings.begin(), report.warnings.end());
  report.warnings = warnings;
  return report;
}

EvalReport EvaluatePresent(const PairList& list, const ResultsFile& results,
                           const std::string& results_file, bool present_only) {
  std::vector<std::string> warnings;
  // present_only: the pairs without a row (a run still going, one shard) are left out of the
  // figures instead of counted as failures (PROTOCOL.md's rule, the default), and the report says
  // so: such figures are not a list's result and not comparable with a complete run's.
  PairList scored = list;
  if (present_only) {
    std::unordered_set<std::string> present;
    for (const auto& r : results.rows) present.insert(r.pair_id);
    std::erase_if(scored.pairs, [&](const Pair& p) { return !present.count(p.id); });
    scored.Reindex();
    warnings.push_back("--present-only: scored the " + std::to_string(scored.pairs.size()) +
                       " of " + std::to_string(list.pairs.size()) +
                       " pairs that have a row; the others are left out, not counted as failures");
  }
  EvalReport report = Evaluate(scored, results, results_file);
  report.warnings = warnings;
  return report;
}

void CheckProvenanceMatches(const Json& provenance, const PairList& list,
                            const std::string& provenance_file) {
  JsonIn in(provenance_file);
  const Json& pairs = in.Object(in.Get(provenance, "pairs", ""), "pairs");
  const std::string sha = in.String(in.Get(pairs, "sha256", "pairs"), "pairs.sha256");
  if (sha != list.sha256)
    in.Fail("pairs.sha256", "these results were made on another pair list (sha256 " + sha +
                                ") than the one given (" + Quoted(list.name) + ", sha256 " +
                                list.sha256 + ")");
}

Json EvalReportToJson(const EvalReport& r) {
  Json j = MetricsToJson(r.overall);
  j["averaging"] = AveragingName(r.averaging);
  j["pairs_name"] = r.pairs_name;
  j["pairs_sha256"] = r.pairs_sha256;
  j["missing"] = r.missing;
  Json per = Json::object();
  for (const auto& [name, m] : r.per_object) per[name] = MetricsToJson(m);
  j["per_object"] = per;
  Json fails = Json::array();
  for (const auto& o : r.outcomes)
    if (o.failure) fails.push_back({{"pair_id", o.pair_id}, {"problem", o.problem}});
  j["failed_pairs"] = fails;
  j["warnings"] = r.warnings;
  return j;
}

std::string FormatEvalReport(const EvalReport& r) {
  std::ostringstream s;
  s << std::fixed;
  size_t w = 7;
  for (const auto& [name, m] : r.per_object) w = std::max(w, name.size());
  auto row = [&](const std::string& name, const Metrics& m) {
    s << std::left << std::setw(static_cast<int>(w)) << name << std::right << std::setw(7) << m.n
      << std::setw(9) << m.failures << std::setw(10) << m.fallbacks << std::setprecision(2)
      << std::setw(11) << m.mean_err_deg << std::setw(11) << m.median_err_deg << std::setw(9)
      << m.acc15_pct << std::setw(9) << m.acc30_pct << "\n";
  };
  s << "pairs: " << r.pairs_name << " (sha256 " << r.pairs_sha256.substr(0, 16) << "..., "
    << AveragingName(r.averaging) << " averaging)\n";
  s << std::left << std::setw(static_cast<int>(w)) << "object" << std::right << std::setw(7) << "n"
    << std::setw(9) << "failures" << std::setw(10) << "fallbacks" << std::setw(11) << "mean_err"
    << std::setw(11) << "median_err" << std::setw(9) << "acc@15" << std::setw(9) << "acc@30"
    << "\n";
  if (r.averaging == Averaging::kPerObject || r.per_object.size() > 1)
    for (const auto& [name, m] : r.per_object) row(name, m);
  row(r.averaging == Averaging::kPerObject ? "mean" : "all", r.overall);
  s << "failures: " << r.overall.failures << " of " << r.overall.n;
  if (r.missing) s << " (" << r.missing << " pairs have no prediction)";
  s << "\n";
  int shown = 0;
  for (const auto& o : r.outcomes) {
    if (!o.failure || o.problem == "no prediction") continue;
    if (++shown > 10) {
      s << "  ...\n";
      break;
    }
    s << "  " << o.pair_id << ": " << o.problem << "\n";
  }
  return s.str();
}

}  // namespace grop
