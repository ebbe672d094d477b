#include "reports/curves.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "reports/text.h"

namespace grop::reports {

namespace {

int ColourOf(const Report& r, const std::string& key) {
  const auto it = std::lower_bound(r.method_keys.begin(), r.method_keys.end(), key);
  return static_cast<int>(it - r.method_keys.begin());
}

std::string CsvNum(double v) {
  return std::isfinite(v) ? Fixed(v, 4) : "";
}

// Acc@30 of each row's method per bin of a per-pair quantity (ListSection's angle_bins or
// visib_bins), with the pairs per bin as grey bars on the right axis; `bin_columns` names the
// CSV's two edge columns.
Figure BinnedFigure(const Report& r, const ListSection& s, const std::string& name,
                    const std::vector<CurveBin>& bins, const std::string& title,
                    const std::string& xlabel, const std::string& bin_columns,
                    const std::string& caption) {
  Figure fig;
  fig.list = s.list;
  PlotSpec& a = fig.plot;
  a.name = name;
  a.title = title;
  a.xlabel = xlabel;
  a.ylabel = "Acc@30 (% of pairs in the bin)";
  a.y2label = "pairs per bin (count)";
  a.xmin = 0;
  a.xmax = bins.empty() ? 1 : bins.back().hi;
  a.ymin = 0;
  a.ymax = 105;
  a.bar_width = bins.empty() ? 1 : 0.8 * (bins[0].hi - bins[0].lo);
  PlotSeries counts;
  counts.title = "pairs per bin (right axis)";
  counts.style = PlotSeries::kCountBars;
  std::ostringstream csv;
  csv << bin_columns << ",count";
  for (const LeaderboardRow& row : s.rows)
    csv << "," << CsvField("acc30_pct " + r.inputs.runs[row.run].label);
  csv << "\n";
  for (const CurveBin& b : bins) {
    if (b.count) counts.points.push_back({0.5 * (b.lo + b.hi), double(b.count), 0, 0});
    csv << CsvNum(b.lo) << "," << CsvNum(b.hi) << "," << b.count;
    for (double v : b.acc30_pct) csv << "," << CsvNum(v);
    csv << "\n";
  }
  a.series.push_back(counts);
  for (size_t m = 0; m < s.rows.size(); ++m) {
    const Run& run = r.inputs.runs[s.rows[m].run];
    PlotSeries ser;
    ser.title = run.label;
    ser.colour = ColourOf(r, run.key);
    for (const CurveBin& b : bins)
      if (b.count) ser.points.push_back({0.5 * (b.lo + b.hi), b.acc30_pct[m], 0, 0});
    a.series.push_back(ser);
  }
  fig.csv = csv.str();
  fig.caption = caption;
  return fig;
}

}  // namespace

std::vector<PlotPoint> ErrorCdf(const EvalReport& e) {
  std::vector<double> err;
  for (const PairOutcome& o : e.outcomes) err.push_back(o.err_deg);
  std::sort(err.begin(), err.end());
  std::vector<PlotPoint> pts;
  for (int k = 0; k <= 360; ++k) {
    const double x = 0.5 * k;
    const double below = std::upper_bound(err.begin(), err.end(), x) - err.begin();
    pts.push_back({x, err.empty() ? 0.0 : 100.0 * below / err.size(), 0, 0});
  }
  return pts;
}

std::vector<Figure> MakeFigures(const Report& r) {
  std::vector<Figure> figs;
  std::set<std::string> used;
  auto unique = [&](std::string name) {
    std::string n = name;
    for (int k = 2; used.count(n); ++k) n = name + "-" + std::to_string(k);
    used.insert(n);
    return n;
  };
  for (const ListSection& s : r.sections) {
    if (s.rows.empty()) continue;
    const PairList& l = r.inputs.lists[s.list];
    const std::string slug = Slug(l.name);

    figs.push_back(BinnedFigure(
        r, s, unique("angle-" + slug), s.angle_bins,
        "Acc@30 against the ground-truth angle: " + l.name,
        "ground-truth angle between reference and query (degrees)", "bin_lo_deg,bin_hi_deg",
        "Acc@30 against the ground-truth angle between reference and query on " + l.name +
            ", in bins of " +
            Fixed(r.options.angle_bin_deg,
                  r.options.angle_bin_deg == std::floor(r.options.angle_bin_deg) ? 0 : 1) +
            " degrees (grey bars: pairs per bin, right axis; pooled over the list's pairs)."));
    if (!s.visib_bins.empty())
      figs.push_back(BinnedFigure(
          r, s, unique("visibility-" + slug), s.visib_bins,
          "Acc@30 against the visible fraction: " + l.name,
          "visible fraction of the object, the smaller of the two views' (BOP visib_fract)",
          "bin_lo,bin_hi",
          "Acc@30 against the pair's visible fraction on " + l.name +
              " (the smaller of its two views' visib_fract: how much of the object occluders and "
              "the frame's edge leave), in bins of 0.1 (grey bars: pairs per bin, right axis; "
              "pooled over the list's pairs)."));

    Figure cdf;
    cdf.list = s.list;
    PlotSpec& c = cdf.plot;
    c.name = unique("cdf-" + slug);
    c.title = "Cumulative distribution of errors: " + l.name;
    c.xlabel = "angular error (degrees)";
    c.ylabel = "pairs with at most this error (%)";
    c.xmin = 0;
    c.xmax = 180;
    c.ymin = 0;
    c.ymax = 100;
    c.xlines = {15, 30};
    std::vector<std::vector<PlotPoint>> curves;
    for (const LeaderboardRow& row : s.rows) {
      const Run& run = r.inputs.runs[row.run];
      PlotSeries ser;
      ser.title = run.label;
      ser.colour = ColourOf(r, run.key);
      ser.style = PlotSeries::kLines;
      ser.points = ErrorCdf(run.eval);
      curves.push_back(ser.points);
      c.series.push_back(ser);
    }
    std::ostringstream ccsv;
    ccsv << "err_deg";
    for (const LeaderboardRow& row : s.rows)
      ccsv << "," << CsvField("pct_at_most " + r.inputs.runs[row.run].label);
    ccsv << "\n";
    for (size_t k = 0; !curves.empty() && k < curves[0].size(); ++k) {
      ccsv << CsvNum(curves[0][k].x);
      for (const auto& cv : curves) ccsv << "," << CsvNum(cv[k].y);
      ccsv << "\n";
    }
    cdf.csv = ccsv.str();
    cdf.caption = "Cumulative distribution of angular errors on " + l.name +
                  " (pooled over pairs; dashed: 15 and 30 degrees).";
    figs.push_back(std::move(cdf));
  }

  for (size_t f = 0; f < r.jitter_families.size(); ++f) {
    const JitterFamily& fam = r.jitter_families[f];
    Figure fig;
    fig.family = static_cast<int>(f);
    PlotSpec& p = fig.plot;
    p.name = unique("jitter-" + Slug(fam.name));
    p.title = "Acc@30 against box jitter: " + fam.name;
    p.xlabel = "box jitter level n (box scale in U(1/(1+n), 1+n), shift up to n/2 of the box)";
    p.ylabel = "Acc@30 (%)";
    const double top = fam.levels.back();
    p.xmin = 0;
    p.xmax = top > 0 ? top * 1.05 : 1;
    p.ymin = 0;
    p.ymax = 105;
    std::ostringstream csv;
    csv << "jitter_level,list";
    for (const auto& label : fam.labels)
      csv << "," << CsvField("acc30_pct " + label) << "," << CsvField("acc30_lo " + label) << ","
          << CsvField("acc30_hi " + label);
    csv << "\n";
    for (size_t li = 0; li < fam.lists.size(); ++li) {
      csv << CsvNum(fam.levels[li]) << "," << CsvField(r.inputs.lists[fam.lists[li]].name);
      for (const auto& pts : fam.acc30)
        csv << "," << CsvNum(pts[li].value) << "," << CsvNum(pts[li].ci.lo) << ","
            << CsvNum(pts[li].ci.hi);
      csv << "\n";
    }
    for (size_t m = 0; m < fam.keys.size(); ++m) {
      PlotSeries ser;
      ser.title = fam.labels[m];
      ser.colour = ColourOf(r, fam.keys[m]);
      ser.style = PlotSeries::kErrorLines;
      for (size_t li = 0; li < fam.lists.size(); ++li) {
        const Estimate& e = fam.acc30[m][li];
        if (std::isfinite(e.value))
          ser.points.push_back({fam.levels[li], e.value, e.ci.lo, e.ci.hi});
      }
      p.series.push_back(ser);
    }
    fig.csv = csv.str();
    fig.caption = "Acc@30 against the box-jitter level over the jitter variants of " + fam.name +
                  " (same pairs, only the boxes change; bars: 95% bootstrap intervals).";
    figs.push_back(std::move(fig));
  }
  return figs;
}

}  // namespace grop::reports
