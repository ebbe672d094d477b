// Scoring a results file against its pair list, exactly as PROTOCOL.md ("Metric") defines it.
//
// - Angular error: acos(clamp((trace(R_pred^T R_gt) - 1) / 2, -1, 1)), degrees.
// - Acc@15 / Acc@30: percentage of pairs whose error is strictly below 15 / 30 degrees.
// - A missing prediction, an `error` row, or a predicted R that is not a rotation counts as the
//   identity rotation and as a failure. `fallback` rows are scored as given and counted.
// - Averaging (from the list): `pooled` takes every figure over all pairs; `per-object` computes
//   every figure per object and reports their unweighted mean (LINEMOD: "mean per object, then the
//   average over objects"); n, failures and fallbacks are always totals.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "grop/json_fields.h"
#include "grop/pair_list.h"
#include "grop/results.h"

namespace grop {

struct Metrics {
  int n = 0;
  int failures = 0;   // missing, error, or not a rotation (scored as the identity)
  int fallbacks = 0;  // status=fallback
  double mean_err_deg = 0, median_err_deg = 0;
  double acc15_pct = 0, acc30_pct = 0;
  double mean_time_s = 0;  // over rows that report a time; NaN when none do
};

// The median: the middle value, or the mean of the middle two for an even count; NaN for no
// values or when any is NaN or infinite (a figure that is missing for some pair). O(n).
double Median(std::vector<double> v);

// Metrics of a set of errors (degrees). Failures and fallbacks are passed through.
Metrics MetricsOf(const std::vector<double>& errors_deg);

struct PairOutcome {
  std::string pair_id, object;
  double err_deg = 0;
  double gt_angle_deg = 0;
  bool failure = false;
  bool fallback = false;
  std::string problem;  // why it is a failure
  double time_s = 0;    // NaN when unknown
};

struct EvalReport {
  std::string pairs_name, pairs_sha256;
  Averaging averaging = Averaging::kPooled;
  Metrics overall;
  std::map<std::string, Metrics> per_object;
  std::vector<PairOutcome> outcomes;  // in pair-list order
  int missing = 0;                    // pairs with no row (included in failures)
  std::vector<std::string> warnings;
};

// Scores `results` against `list`. Throws FormatError (naming results_file, the line and the
// field) for a row whose pair id is not in the list or appears twice.
EvalReport Evaluate(const PairList& list, const ResultsFile& results,
                    const std::string& results_file);

// `grop eval`'s scoring of a results file: its provenance (beside it) checked against `list`
// (CheckProvenanceMatches; a missing one is a warning), its rows read (a torn last line is a
// warning), then Evaluate. present_only scores only the pairs that have a row (a partial run, a
// shard), with a warning saying so; by default a missing pair is a failure. The warnings are in
// the report's `warnings`, without the "grop: warning: " the command line puts before them.
EvalReport EvaluateResultsFile(const PairList& list, const std::string& results_file,
                               bool present_only = false);
// Its last step, for rows read already (the Python module scores predictions in memory so):
// Evaluate, of only the pairs that have a row when present_only, with its warning.
EvalReport EvaluatePresent(const PairList& list, const ResultsFile& results,
                           const std::string& results_file, bool present_only);

// Refuses (FormatError) provenance that names a different pair list hash than `list`'s, with
// both hashes in the message.
void CheckProvenanceMatches(const Json& provenance, const PairList& list,
                            const std::string& provenance_file);

// JSON with at least: n, failures, mean_err_deg, median_err_deg, acc15_pct, acc30_pct,
// per_object (same keys per object), averaging, pairs_sha256.
Json EvalReportToJson(const EvalReport& r);
// A human-readable table: one row per object (for per-object lists) and the benchmark figure.
std::string FormatEvalReport(const EvalReport& r);

}  // namespace grop
