// Robustness curves of a report: the plots and the numbers behind them.
#pragma once

#include <string>
#include <vector>

#include "reports/plots.h"
#include "reports/report.h"

namespace grop::reports {

// A figure of the report: its plot, where it belongs, and its data as CSV.
struct Figure {
  int list = -1;    // the section it belongs to, or -1 for a jitter family
  int family = -1;  // index into Report::jitter_families, or -1
  std::string caption;
  PlotSpec plot;
  std::string csv;  // the plotted numbers (curves/NAME.csv)
};

// Acc@30 against the ground-truth angle (one per list with results), against the visible fraction
// (one per list whose views record it: ListSection::visib_bins), the CDF of errors (one per list),
// and Acc@30 against the box-jitter level (one per jitter family). Names are unique.
std::vector<Figure> MakeFigures(const Report& r);

// CDF sample points: the percentage of pairs with error <= x, for x = 0, 0.5, ..., 180 degrees.
std::vector<PlotPoint> ErrorCdf(const EvalReport& e);

}  // namespace grop::reports
