// The report's tables: leaderboard (CSV, Markdown, LaTeX), per-object tables, paired tests.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "reports/report.h"
#include "reports/tables_internal.h"
#include "reports/text.h"

namespace grop::reports {

namespace detail {

std::string Sig3(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string OrDash(std::string text) {
  return text.empty() ? std::string(1, '-') : text;
}

std::string BootstrapP(double p, int resamples) {
  if (p == 0) return "p<" + Sig3(2.0 / resamples);  // no replicate crossed zero
  return FormatP(p);
}

std::string Column::Text(double v) const {
  return has_ci ? Fixed(v, 1) : Sig3(v);
}

std::vector<Column> PaperColumns() {
  auto plain = [](double LeaderboardRow::*f) {
    return [f](const LeaderboardRow& r) { return Estimate{r.*f, {NAN, NAN}}; };
  };
  return {
      {"Mean err. (deg)", "Mean err.\\ ($^\\circ$) $\\downarrow$",
       [](const LeaderboardRow& r) { return r.mean_err_deg; }, true, true},
      {"Median err. (deg)", "Median err.\\ ($^\\circ$) $\\downarrow$",
       [](const LeaderboardRow& r) { return r.median_err_deg; }, true, true},
      {"Acc@15 (%)", "Acc@15 (\\%) $\\uparrow$",
       [](const LeaderboardRow& r) { return r.acc15_pct; }, true, false},
      {"Acc@30 (%)", "Acc@30 (\\%) $\\uparrow$",
       [](const LeaderboardRow& r) { return r.acc30_pct; }, true, false},
      {"Time (s/pair)", "Time (s) $\\downarrow$", plain(&LeaderboardRow::mean_time_s), false, true},
  };
}

// Per column, whether each row holds the best displayed value.
std::vector<std::vector<bool>> BestMask(const std::vector<LeaderboardRow>& rows,
                                        const std::vector<Column>& cols) {
  std::vector<std::vector<bool>> mask(rows.size(), std::vector<bool>(cols.size(), false));
  for (size_t c = 0; c < cols.size(); ++c) {
    double best = NAN;
    std::vector<double> shown(rows.size(), NAN);
    for (size_t i = 0; i < rows.size(); ++i) {
      const std::string t = cols[c].Text(cols[c].get(rows[i]).value);
      if (t.empty()) continue;
      shown[i] = std::stod(t);
      if (std::isnan(best) || (cols[c].lower_is_better ? shown[i] < best : shown[i] > best))
        best = shown[i];
    }
    if (rows.size() < 2) continue;  // nothing to compare
    for (size_t i = 0; i < rows.size(); ++i) mask[i][c] = !std::isnan(best) && shown[i] == best;
  }
  return mask;
}

std::string CiText(const Interval& ci, int digits) {
  if (!std::isfinite(ci.lo)) return "";
  std::string o(1, '[');
  o.append(Fixed(ci.lo, digits)).append(", ").append(Fixed(ci.hi, digits)).append("]");
  return o;
}

const char* AveragingText(Averaging a) {
  return a == Averaging::kPerObject ? "mean over objects" : "pooled over pairs";
}

std::string ListHeadline(const Report& r, const ListSection& s) {
  const PairList& l = r.inputs.lists[s.list];
  std::ostringstream o;
  o << l.pairs.size() << " pairs, " << l.Objects().size() << " object"
    << (l.Objects().size() == 1 ? "" : "s") << ", figures " << AveragingText(l.averaging)
    << ", sha256 " << l.sha256.substr(0, 16) << "...";
  const double j = JitterLevel(l);
  if (j > 0) o << ", box jitter " << Sig3(j);
  return o.str();
}

std::string Significant(const Comparison& c, double alpha) {
  std::vector<std::string> s;
  if (c.acc30.p < alpha) s.push_back("Acc@30");
  if (c.acc15.p < alpha) s.push_back("Acc@15");
  if (c.p_mean_err < alpha) s.push_back("mean err.");
  if (s.empty()) return "none";
  std::string o;
  for (const auto& x : s) o += (o.empty() ? "" : ", ") + x;
  return o;
}

const PerObjectMetric kPerObjectMetrics[3] = {
    {"Mean err. (deg)", "Mean err.\\ ($^\\circ$)", &Metrics::mean_err_deg},
    {"Acc@15 (%)", "Acc@15 (\\%)", &Metrics::acc15_pct},
    {"Acc@30 (%)", "Acc@30 (\\%)", &Metrics::acc30_pct},
};

}  // namespace detail

using namespace detail;

std::string LeaderboardCsv(const Report& r) {
  std::ostringstream o;
  o << "list,list_sha256,averaging,method,options,n,failures,fallbacks,"
       "mean_err_deg,mean_err_lo,mean_err_hi,median_err_deg,median_err_lo,median_err_hi,"
       "acc15_pct,acc15_lo,acc15_hi,acc30_pct,acc30_lo,acc30_hi,mean_time_s,median_time_s,"
       "threads,acc30_vs_best,results\n";
  auto est = [](const Estimate& e) {
    return Fixed(e.value, 4) + "," + Fixed(e.ci.lo, 4) + "," + Fixed(e.ci.hi, 4);
  };
  for (const ListSection& s : r.sections) {
    const PairList& l = r.inputs.lists[s.list];
    for (const LeaderboardRow& row : s.rows) {
      const Run& run = r.inputs.runs[row.run];
      o << CsvField(l.name) << "," << l.sha256 << "," << AveragingName(l.averaging) << ","
        << CsvField(run.method) << "," << CsvField(run.options.dump()) << "," << row.n << ","
        << row.failures << "," << row.fallbacks << "," << est(row.mean_err_deg) << ","
        << est(row.median_err_deg) << "," << est(row.acc15_pct) << "," << est(row.acc30_pct) << ","
        << Fixed(row.mean_time_s, 6) << "," << Fixed(row.median_time_s, 6) << ","
        << CsvField(row.threads) << "," << CsvField(row.acc30_vs_best) << ","
        << CsvField(run.results_path.string()) << "\n";
    }
  }
  return o.str();
}

std::string SignificanceCsv(const Report& r) {
  std::ostringstream o;
  o << "list,method_a,method_b,"
       "acc30_diff_pp,acc30_diff_lo,acc30_diff_hi,acc30_only_a,acc30_only_b,acc30_mcnemar_p,"
       "acc15_diff_pp,acc15_diff_lo,acc15_diff_hi,acc15_only_a,acc15_only_b,acc15_mcnemar_p,"
       "mean_err_diff_deg,mean_err_diff_lo,mean_err_diff_hi,mean_err_bootstrap_p,significant\n";
  auto p = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return std::string(buf);
  };
  for (const ListSection& s : r.sections) {
    const PairList& l = r.inputs.lists[s.list];
    for (const Comparison& c : s.comparisons) {
      auto diff = [](const Estimate& e) {
        return Fixed(e.value, 4) + "," + Fixed(e.ci.lo, 4) + "," + Fixed(e.ci.hi, 4);
      };
      o << CsvField(l.name) << "," << CsvField(r.inputs.runs[c.a].label) << ","
        << CsvField(r.inputs.runs[c.b].label) << "," << diff(c.d_acc30_pct) << "," << c.acc30.only_a
        << "," << c.acc30.only_b << "," << p(c.acc30.p) << "," << diff(c.d_acc15_pct) << ","
        << c.acc15.only_a << "," << c.acc15.only_b << "," << p(c.acc15.p) << ","
        << diff(c.d_mean_err_deg) << "," << p(c.p_mean_err) << ","
        << CsvField(Significant(c, r.options.alpha)) << "\n";
    }
  }
  return o.str();
}

std::string PerObjectCsv(const Report& r) {
  std::ostringstream o;
  o << "list,method,object,n,failures,fallbacks,mean_err_deg,median_err_deg,acc15_pct,acc30_pct\n";
  for (const ListSection& s : r.sections) {
    const PairList& l = r.inputs.lists[s.list];
    if (l.averaging != Averaging::kPerObject) continue;
    for (const LeaderboardRow& row : s.rows) {
      const Run& run = r.inputs.runs[row.run];
      for (const auto& [object, m] : run.eval.per_object)
        o << CsvField(l.name) << "," << CsvField(run.label) << "," << CsvField(object) << "," << m.n
          << "," << m.failures << "," << m.fallbacks << "," << Fixed(m.mean_err_deg, 4) << ","
          << Fixed(m.median_err_deg, 4) << "," << Fixed(m.acc15_pct, 4) << ","
          << Fixed(m.acc30_pct, 4) << "\n";
    }
  }
  return o.str();
}

std::string LeaderboardMarkdown(const Report& r) {
  std::ostringstream o;
  const auto cols = PaperColumns();
  o << "# Leaderboard\n\n"
    << "Figures as `grop eval` computes them (angular error in degrees; Acc@15 and Acc@30: "
       "percentage of pairs with an error strictly below 15 and 30 degrees). Brackets: 95% "
       "bootstrap interval ("
    << r.options.bootstrap << " resamples, seed " << r.options.seed
    << "; pairs resampled, within objects for per-object lists). Best value per column in bold. "
       "*vs best*: exact McNemar test of the Acc@30 gap to the first row (n.s.: not significant "
       "at "
    << r.options.alpha
    << ", uncorrected for multiple comparisons). *Threads*: the threads behind the times (the "
       "runner's workers times the method's own threads, or the run's thread budget for a method "
       "that runs as one parallel worker; several, joined by +: the rows were written by sessions "
       "with different counts, the most rows first); times per pair compare only at equal "
       "counts.\n";
  for (const ListSection& s : r.sections) {
    if (s.rows.empty()) continue;
    const PairList& l = r.inputs.lists[s.list];
    o << "\n## " << MarkdownCell(l.name) << "\n\n" << ListHeadline(r, s) << "\n\n";
    o << "| Method | n | Failures | Fallbacks |";
    for (const Column& c : cols) o << " " << c.md << " |";
    o << " Median time (s/pair) | Threads | Acc@30 vs best |\n|:--|--:|--:|--:|";
    for (size_t i = 0; i < cols.size(); ++i) o << "--:|";
    o << "--:|--:|:--|\n";
    const auto best = BestMask(s.rows, cols);
    for (size_t i = 0; i < s.rows.size(); ++i) {
      const LeaderboardRow& row = s.rows[i];
      o << "| " << MarkdownCell(r.inputs.runs[row.run].label) << " | " << row.n << " | "
        << row.failures << " | " << row.fallbacks << " |";
      for (size_t c = 0; c < cols.size(); ++c) {
        const Estimate e = cols[c].get(row);
        std::string t = OrDash(cols[c].Text(e.value));
        if (best[i][c]) t = std::string("**").append(t).append("**");
        if (cols[c].has_ci && std::isfinite(e.ci.lo)) t.append(" ").append(CiText(e.ci));
        o << " " << t << " |";
      }
      const std::string mt = Sig3(row.median_time_s);
      o << " " << (mt.empty() ? "-" : mt) << " | " << OrDash(row.threads) << " | "
        << row.acc30_vs_best << " |\n";
    }
    if (!s.comparisons.empty()) {
      o << "\n### Paired tests (" << MarkdownCell(l.name) << ")\n\n"
        << "Differences are A minus B with paired-bootstrap 95% intervals; McNemar: exact test "
           "on the pairs where exactly one method succeeds (counts A-only / B-only).\n\n"
        << "| A | B | Acc@30 diff (pp) | McNemar | Acc@15 diff (pp) | McNemar | Mean err. diff "
           "(deg) | Bootstrap | Significant |\n|:--|:--|--:|--:|--:|--:|--:|--:|:--|\n";
      for (const Comparison& c : s.comparisons) {
        auto d = [](const Estimate& e) { return Fixed(e.value, 1) + " " + CiText(e.ci); };
        o << "| " << MarkdownCell(r.inputs.runs[c.a].label) << " | "
          << MarkdownCell(r.inputs.runs[c.b].label) << " | " << d(c.d_acc30_pct) << " | "
          << FormatP(c.acc30.p) << " (" << c.acc30.only_a << "/" << c.acc30.only_b << ") | "
          << d(c.d_acc15_pct) << " | " << FormatP(c.acc15.p) << " (" << c.acc15.only_a << "/"
          << c.acc15.only_b << ") | " << d(c.d_mean_err_deg) << " | "
          << BootstrapP(c.p_mean_err, r.options.bootstrap) << " | "
          << Significant(c, r.options.alpha) << " |\n";
      }
    }
    if (l.averaging == Averaging::kPerObject) {
      const auto objects = l.Objects();
      for (const PerObjectMetric& pm : kPerObjectMetrics) {
        o << "\n### Per object: " << pm.md << " (" << MarkdownCell(l.name) << ")\n\n| Method |";
        for (const auto& obj : objects) o << " " << MarkdownCell(obj) << " |";
        o << " Mean |\n|:--|";
        for (size_t i = 0; i <= objects.size(); ++i) o << "--:|";
        o << "\n";
        for (const LeaderboardRow& row : s.rows) {
          const Run& run = r.inputs.runs[row.run];
          o << "| " << MarkdownCell(run.label) << " |";
          for (const auto& obj : objects) {
            auto it = run.eval.per_object.find(obj);
            o << " " << (it == run.eval.per_object.end() ? "-" : Fixed(it->second.*pm.field, 1))
              << " |";
          }
          o << " " << Fixed(run.eval.overall.*pm.field, 1) << " |\n";
        }
      }
    }
  }
  return o.str();
}

std::string LeaderboardLatex(const Report& r) {
  std::ostringstream o;
  const auto cols = PaperColumns();
  o << "% Made by `grop report` (" << r.options.bootstrap << " bootstrap resamples, seed "
    << r.options.seed << "). Needs \\usepackage{booktabs}.\n";
  for (const ListSection& s : r.sections) {
    if (s.rows.empty()) continue;
    const PairList& l = r.inputs.lists[s.list];
    const std::string name = LatexEscape(l.name);
    o << "\n\\begin{table}[t]\n\\centering\n\\small\n\\caption{" << name << ": " << l.pairs.size()
      << " pairs, figures " << AveragingText(l.averaging)
      << ". Angular error in degrees, Acc@15 and Acc@30 in percent, with 95\\% bootstrap "
         "intervals; best in bold.}\n\\label{tab:grop-"
      << Slug(l.name) << "}\n\\begin{tabular}{l" << std::string(cols.size(), 'r')
      << "}\n\\toprule\nMethod";
    for (const Column& c : cols) o << " & " << c.tex;
    o << " \\\\\n\\midrule\n";
    const auto best = BestMask(s.rows, cols);
    for (size_t i = 0; i < s.rows.size(); ++i) {
      const LeaderboardRow& row = s.rows[i];
      o << LatexEscape(r.inputs.runs[row.run].label);
      for (size_t c = 0; c < cols.size(); ++c) {
        const Estimate e = cols[c].get(row);
        std::string t = cols[c].Text(e.value);
        if (t.empty()) t.assign("--");
        if (best[i][c]) t = std::string("\\textbf{").append(t).append("}");
        if (cols[c].has_ci && std::isfinite(e.ci.lo))
          t.append(" {\\scriptsize ").append(CiText(e.ci)).append("}");
        o << " & " << t;
      }
      o << " \\\\\n";
    }
    o << "\\bottomrule\n\\end{tabular}\n\\end{table}\n";
    if (l.averaging == Averaging::kPerObject) {
      const auto objects = l.Objects();
      o << "\n\\begin{table}[t]\n\\centering\n\\small\n\\caption{" << name
        << ": per object.}\n\\label{tab:grop-" << Slug(l.name) << "-per-object}\n\\begin{tabular}{l"
        << std::string(objects.size() + 1, 'r') << "}\n\\toprule\nMethod";
      for (const auto& obj : objects) o << " & " << LatexEscape(obj);
      o << " & Mean \\\\\n";
      for (const PerObjectMetric& pm : kPerObjectMetrics) {
        o << "\\midrule\n\\multicolumn{" << objects.size() + 2 << "}{l}{\\emph{" << pm.tex
          << "}} \\\\\n";
        for (const LeaderboardRow& row : s.rows) {
          const Run& run = r.inputs.runs[row.run];
          o << LatexEscape(run.label);
          for (const auto& obj : objects) {
            auto it = run.eval.per_object.find(obj);
            o << " & " << (it == run.eval.per_object.end() ? "--" : Fixed(it->second.*pm.field, 1));
          }
          o << " & " << Fixed(run.eval.overall.*pm.field, 1) << " \\\\\n";
        }
      }
      o << "\\bottomrule\n\\end{tabular}\n\\end{table}\n";
    }
  }
  return o.str();
}

}  // namespace grop::reports
