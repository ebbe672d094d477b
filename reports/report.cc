#include "reports/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "grop/error.h"
#include "grop/pair_stats.h"
#include "grop/random.h"
#include "reports/text.h"

namespace grop::reports {

namespace {

double MedianOf(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

using Field = double Figures::*;

Interval CiOf(const std::vector<Figures>& boots, Field f) {
  std::vector<double> v;
  v.reserve(boots.size());
  for (const Figures& b : boots) v.push_back(b.*f);
  return Percentile95(std::move(v));
}

std::vector<double> Differences(const std::vector<Figures>& a, const std::vector<Figures>& b,
                                Field f) {
  std::vector<double> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) d[i] = a[i].*f - b[i].*f;
  return d;
}

std::vector<bool> Successes(const EvalReport& e, double threshold_deg) {
  std::vector<bool> s;
  s.reserve(e.outcomes.size());
  for (const PairOutcome& o : e.outcomes) s.push_back(o.err_deg < threshold_deg);
  return s;
}

// A list's identity apart from its boxes: pair ids with their objects, sorted.
std::string PairSignature(const PairList& list) {
  std::vector<std::string> items;
  items.reserve(list.pairs.size());
  for (const Pair& p : list.pairs) items.push_back(p.id + '\x1f' + p.object);
  std::sort(items.begin(), items.end());
  std::string s;
  for (const auto& i : items) s += i + '\x1e';
  return s;
}

const Json* NumberOrNull(const Json& j) {
  return j.is_number() ? &j : nullptr;
}

// Acc@30 of each row's run per bin of `value` (one per pair of the list), in bins of `width` from
// 0 to `top` (the last bin includes `top`). A pair is in bin k when edge(k) <= value <
// edge(k + 1), the bins' own edges: the quotient alone puts 0.7 in [0.6, 0.7) (0.7 / 0.1 is
// 6.999...), and k * width puts 0.3 there too (3 * 0.1 is above the double 0.3), so where
// 1 / width is a whole number the edges are k / (1 / width), the doubles nearest the decimals.
std::vector<CurveBin> BinAcc30(const std::vector<double>& value, double top, double width,
                               const std::vector<LeaderboardRow>& rows, const Inputs& in) {
  const int nbins = static_cast<int>(std::ceil(top / width - 1e-9));
  const double per_unit = std::round(1.0 / width);
  const bool whole = per_unit >= 1 && std::abs(1.0 / width - per_unit) < 1e-9;
  auto edge = [&](int k) { return whole ? k / per_unit : k * width; };
  std::vector<CurveBin> bins(nbins);
  for (int k = 0; k < nbins; ++k) {
    bins[k].lo = edge(k);
    bins[k].hi = std::min(top, edge(k + 1));
  }
  std::vector<int> bin_of(value.size());
  for (size_t i = 0; i < value.size(); ++i) {
    int k = static_cast<int>(value[i] / width);
    if (edge(k + 1) <= value[i]) ++k;
    if (edge(k) > value[i]) --k;
    bin_of[i] = std::clamp(k, 0, nbins - 1);
    ++bins[bin_of[i]].count;
  }
  for (const LeaderboardRow& row : rows) {
    std::vector<int> hits(nbins, 0);
    const auto& outs = in.runs[row.run].eval.outcomes;
    for (size_t i = 0; i < outs.size(); ++i) hits[bin_of[i]] += outs[i].err_deg < 30.0;
    for (int k = 0; k < nbins; ++k) {
      const int n = bins[k].count;
      bins[k].acc30_pct.push_back(n ? 100.0 * hits[k] / n : kNaN);
    }
  }
  return bins;
}

}  // namespace

void ReportOptions::Check() const {
  if (bootstrap < 1)
    throw UsageError("--bootstrap must be at least 1, got " + std::to_string(bootstrap));
  if (!(alpha > 0 && alpha < 1)) throw UsageError("alpha must be in (0, 1)");
  if (!(angle_bin_deg > 0 && angle_bin_deg <= 180))
    throw UsageError("the angle bin width must be in (0, 180] degrees");
  if (gallery < 0)
    throw UsageError("--gallery " + std::to_string(gallery) + ": must be at least 1");
  if (gallery_size < 32 || gallery_size > 1024)
    throw UsageError("--gallery-size " + std::to_string(gallery_size) +
                     ": must be in [32, 1024] pixels");
}

double JitterLevel(const PairList& list) {
  const Json& p = list.protocol;
  if (!p.is_object()) return 0;
  for (const char* key : {"jitter", "box_jitter", "jitter_level", "bbox_noise", "box_noise"}) {
    auto it = p.find(key);
    if (it == p.end()) continue;
    if (const Json* n = NumberOrNull(*it)) return n->get<double>();
    if (it->is_object())
      for (const char* sub : {"level", "noise", "n"}) {
        auto s = it->find(sub);
        if (s != it->end() && s->is_number()) return s->get<double>();
      }
  }
  return 0;
}

std::string ThreadsText(const std::optional<Json>& provenance) {
  if (!provenance || !provenance->is_object()) return "";
  const Json& prov = *provenance;
  auto integer = [](const Json& j, const char* key) -> int64_t {
    auto it = j.find(key);
    return it != j.end() && it->is_number_integer() ? it->get<int64_t>() : 0;
  };
  // The method's own `threads` option, when it has one and sets it (> 0).
  int64_t per_worker = 0;
  if (auto m = prov.find("method"); m != prov.end() && m->is_object())
    if (auto o = m->find("options"); o != m->end() && o->is_object())
      per_worker = integer(*o, "threads");
  auto threads_of = [&](const Json& session) -> int64_t {
    const int64_t workers = integer(session, "threads");
    if (workers <= 0) return 0;
    if (per_worker > 0) return workers * per_worker;
    const int64_t budget = integer(session, "thread_budget");  // absent before December 23
    return budget > 0 ? budget : workers;
  };
  std::map<int64_t, int64_t> rows;  // threads -> rows written
  if (auto it = prov.find("sessions"); it != prov.end() && it->is_array())
    for (const Json& s : *it) {
      if (!s.is_object()) continue;
      const int64_t t = threads_of(s), w = integer(s, "rows_written");
      if (t > 0 && w > 0) rows[t] += w;
    }
  if (rows.empty()) {
    const int64_t t = threads_of(prov);
    return t > 0 ? std::to_string(t) : "";
  }
  std::vector<std::pair<int64_t, int64_t>> order(rows.begin(), rows.end());
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  std::string o;
  for (const auto& [t, n] : order) o += (o.empty() ? "" : "+") + std::to_string(t);
  return o;
}

Report BuildReport(Inputs inputs, const ReportOptions& options) {
  options.Check();
  Report r;
  r.inputs = std::move(inputs);
  r.options = options;
  const Inputs& in = r.inputs;

  std::set<std::string> keys;
  for (const Run& run : in.runs) keys.insert(run.key);
  r.method_keys.assign(keys.begin(), keys.end());

  // Bootstrap replicates per run (same draws for every run of a list: paired).
  std::vector<std::vector<Figures>> boots(in.runs.size());
  for (size_t l = 0; l < in.lists.size(); ++l) {
    const PairList& list = in.lists[l];
    const auto strata = StrataOf(list);
    const uint64_t seed = DeriveSeed(options.seed, "list/" + list.sha256);
    ListSection sec;
    sec.list = static_cast<int>(l);
    for (size_t i = 0; i < in.runs.size(); ++i) {
      const Run& run = in.runs[i];
      if (run.list != static_cast<int>(l)) continue;
      std::vector<double> err, times;
      err.reserve(run.eval.outcomes.size());
      for (const PairOutcome& o : run.eval.outcomes) {
        err.push_back(o.err_deg);
        if (std::isfinite(o.time_s)) times.push_back(o.time_s);
      }
      boots[i] = BootstrapFigures(err, strata, seed, options.bootstrap);
      const Metrics& m = run.eval.overall;
      LeaderboardRow row;
      row.run = static_cast<int>(i);
      row.n = m.n;
      row.failures = m.failures;
      row.fallbacks = m.fallbacks;
      row.mean_err_deg = {m.mean_err_deg, CiOf(boots[i], &Figures::mean_err_deg)};
      row.median_err_deg = {m.median_err_deg, CiOf(boots[i], &Figures::median_err_deg)};
      row.acc15_pct = {m.acc15_pct, CiOf(boots[i], &Figures::acc15_pct)};
      row.acc30_pct = {m.acc30_pct, CiOf(boots[i], &Figures::acc30_pct)};
      row.mean_time_s = m.mean_time_s;
      row.median_time_s = MedianOf(times);
      row.threads = ThreadsText(run.provenance);
      sec.rows.push_back(row);
    }
    std::sort(sec.rows.begin(), sec.rows.end(),
              [&](const LeaderboardRow& a, const LeaderboardRow& b) {
                if (a.acc30_pct.value != b.acc30_pct.value)
                  return a.acc30_pct.value > b.acc30_pct.value;
                if (a.mean_err_deg.value != b.mean_err_deg.value)
                  return a.mean_err_deg.value < b.mean_err_deg.value;
                return in.runs[a.run].label < in.runs[b.run].label;
              });

    for (size_t x = 0; x < sec.rows.size(); ++x)
      for (size_t y = x + 1; y < sec.rows.size(); ++y) {
        const int a = sec.rows[x].run, b = sec.rows[y].run;
        const EvalReport &ea = in.runs[a].eval, &eb = in.runs[b].eval;
        Comparison c;
        c.a = a;
        c.b = b;
        c.acc15 = McNemarExact(Successes(ea, 15), Successes(eb, 15));
        c.acc30 = McNemarExact(Successes(ea, 30), Successes(eb, 30));
        auto diff = [&](Field f, double va, double vb) {
          return Estimate{va - vb, Percentile95(Differences(boots[a], boots[b], f))};
        };
        c.d_acc15_pct = diff(&Figures::acc15_pct, ea.overall.acc15_pct, eb.overall.acc15_pct);
        c.d_acc30_pct = diff(&Figures::acc30_pct, ea.overall.acc30_pct, eb.overall.acc30_pct);
        c.d_mean_err_deg =
            diff(&Figures::mean_err_deg, ea.overall.mean_err_deg, eb.overall.mean_err_deg);
        c.p_mean_err = BootstrapPValue(Differences(boots[a], boots[b], &Figures::mean_err_deg));
        sec.comparisons.push_back(c);
      }
    for (size_t x = 0; x < sec.rows.size(); ++x) {
      if (x == 0) {
        sec.rows[x].acc30_vs_best = "best";
        continue;
      }
      const Comparison& c = sec.comparisons[x - 1];  // row 0 against row x
      sec.rows[x].acc30_vs_best = (c.acc30.p < options.alpha ? "" : "n.s. ") + FormatP(c.acc30.p);
    }

    // Acc@30 against the ground-truth angle, and against the visible fraction where every
    // view records it.
    std::vector<double> angle(list.pairs.size()), visib(list.pairs.size());
    bool all_visib = !list.pairs.empty();
    for (size_t i = 0; i < list.pairs.size(); ++i) {
      angle[i] = list.pairs[i].angle_deg;
      visib[i] = PairVisibleFraction(list.pairs[i]);
      all_visib &= std::isfinite(visib[i]);
    }
    sec.angle_bins = BinAcc30(angle, 180.0, options.angle_bin_deg, sec.rows, in);
    if (all_visib) sec.visib_bins = BinAcc30(visib, 1.0, 0.1, sec.rows, in);
    r.sections.push_back(std::move(sec));
  }

  // Jitter families.
  std::map<std::string, std::vector<int>> by_signature;
  for (size_t l = 0; l < in.lists.size(); ++l)
    by_signature[PairSignature(in.lists[l])].push_back(static_cast<int>(l));
  for (auto& [sig, lists] : by_signature) {
    if (lists.size() < 2) continue;
    std::sort(lists.begin(), lists.end(), [&](int a, int b) {
      const double la = JitterLevel(in.lists[a]), lb = JitterLevel(in.lists[b]);
      return la != lb ? la < lb : in.lists[a].name < in.lists[b].name;
    });
    JitterFamily fam;
    fam.lists = lists;
    for (int l : lists) fam.levels.push_back(JitterLevel(in.lists[l]));
    if (std::adjacent_find(fam.levels.begin(), fam.levels.end()) != fam.levels.end()) {
      std::string names;
      for (int l : lists) names += (names.empty() ? "" : ", ") + in.lists[l].name;
      r.inputs.warnings.push_back("lists " + names +
                                  " hold the same pairs but some share a jitter level: no jitter "
                                  "curve is drawn for them");
      continue;
    }
    fam.name = in.lists[lists[0]].name;
    std::map<std::string, std::string> labels;
    for (const Run& run : in.runs)
      if (std::find(lists.begin(), lists.end(), run.list) != lists.end())
        labels[run.key] = run.label;
    for (const auto& [key, label] : labels) {
      fam.keys.push_back(key);
      fam.labels.push_back(label);
      std::vector<Estimate> points(lists.size(), Estimate{kNaN, {kNaN, kNaN}});
      for (size_t li = 0; li < lists.size(); ++li)
        for (const LeaderboardRow& row : r.sections[lists[li]].rows)
          if (in.runs[row.run].key == key) points[li] = row.acc30_pct;
      fam.acc30.push_back(points);
    }
    r.jitter_families.push_back(std::move(fam));
  }
  r.gallery = BuildGallery(r);
  return r;
}

}  // namespace grop::reports
