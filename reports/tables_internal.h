// Shared between the table writers (tables.cc) and the HTML page (html.cc); not a public API.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "reports/report.h"

namespace grop::reports::detail {

std::string Sig3(double v);  // "%.3g"; "" for NaN
// A paired-bootstrap p-value; 0 (no replicate crossed zero) shows as "p<2/B".
std::string BootstrapP(double p, int resamples);
// The text, or "-" when it is empty.
std::string OrDash(std::string text);

// A displayed column of the paper tables; the best value is judged on the displayed (rounded)
// values, so rows that print the same number are all bold.
struct Column {
  std::string md, tex;  // headers
  std::function<Estimate(const LeaderboardRow&)> get;
  bool has_ci = true;
  bool lower_is_better = false;
  std::string Text(double v) const;
};
std::vector<Column> PaperColumns();
// mask[row][column]: the row holds the column's best displayed value (never with a single row).
std::vector<std::vector<bool>> BestMask(const std::vector<LeaderboardRow>& rows,
                                        const std::vector<Column>& cols);
std::string CiText(const Interval& ci, int digits = 1);
const char* AveragingText(Averaging a);
std::string ListHeadline(const Report& r, const ListSection& s);
// Which of Acc@30, Acc@15, mean error differ significantly at alpha: "Acc@30, Acc@15" or "none".
std::string Significant(const Comparison& c, double alpha);

struct PerObjectMetric {
  const char* md;
  const char* tex;
  double Metrics::*field;
};
extern const PerObjectMetric kPerObjectMetrics[3];

}  // namespace grop::reports::detail
