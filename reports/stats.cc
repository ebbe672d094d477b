#include "reports/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "grop/eval.h"  // Median
#include "grop/random.h"

namespace grop::reports {

namespace {

// Figures of one stratum's values. Median copies them, which costs about a tenth of a bootstrap
// resample's loop (measured standalone; an in-place median would win that back).
Figures StratumFigures(const std::vector<double>& e) {
  Figures f;
  const size_t n = e.size();
  if (n == 0) return {kNaN, kNaN, kNaN, kNaN};
  double sum = 0;
  size_t below15 = 0, below30 = 0;
  for (double v : e) {
    sum += v;
    below15 += v < 15.0;
    below30 += v < 30.0;
  }
  f.mean_err_deg = sum / n;
  f.acc15_pct = 100.0 * below15 / n;
  f.acc30_pct = 100.0 * below30 / n;
  f.median_err_deg = Median(e);
  return f;
}

Figures Average(const std::vector<Figures>& per) {
  Figures f;
  if (per.empty()) return {kNaN, kNaN, kNaN, kNaN};
  for (const Figures& p : per) {
    f.mean_err_deg += p.mean_err_deg;
    f.median_err_deg += p.median_err_deg;
    f.acc15_pct += p.acc15_pct;
    f.acc30_pct += p.acc30_pct;
  }
  const double k = static_cast<double>(per.size());
  f.mean_err_deg /= k;
  f.median_err_deg /= k;
  f.acc15_pct /= k;
  f.acc30_pct /= k;
  return f;
}

}  // namespace

std::vector<std::vector<int>> StrataOf(const PairList& list) {
  std::vector<std::vector<int>> strata;
  if (list.averaging == Averaging::kPerObject) {
    const std::vector<std::string> objects = list.Objects();
    strata.resize(objects.size());
    for (size_t i = 0; i < list.pairs.size(); ++i) {
      const auto it = std::lower_bound(objects.begin(), objects.end(), list.pairs[i].object);
      strata[it - objects.begin()].push_back(static_cast<int>(i));
    }
  } else {
    strata.emplace_back();
    for (size_t i = 0; i < list.pairs.size(); ++i) strata[0].push_back(static_cast<int>(i));
  }
  return strata;
}

Figures FiguresOf(const std::vector<double>& err_deg, const std::vector<std::vector<int>>& strata) {
  std::vector<Figures> per;
  std::vector<double> e;
  for (const auto& s : strata) {
    e.clear();
    for (int i : s) e.push_back(err_deg.at(i));
    per.push_back(StratumFigures(e));
  }
  return Average(per);
}

std::vector<Figures> BootstrapFigures(const std::vector<double>& err_deg,
                                      const std::vector<std::vector<int>>& strata, uint64_t seed,
                                      int resamples) {
  std::vector<Figures> out;
  out.reserve(resamples);
  std::vector<Figures> per(strata.size());
  std::vector<double> e;
  for (int b = 0; b < resamples; ++b) {
    Rng rng(seed, "bootstrap/" + std::to_string(b));
    for (size_t s = 0; s < strata.size(); ++s) {
      const auto& st = strata[s];
      e.resize(st.size());
      for (size_t k = 0; k < st.size(); ++k) e[k] = err_deg.at(st[rng.Below(st.size())]);
      per[s] = StratumFigures(e);
    }
    out.push_back(Average(per));
  }
  return out;
}

Interval Percentile95(std::vector<double> v) {
  if (v.empty()) return {kNaN, kNaN};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const double pos = q * (v.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const size_t j = std::min(i + 1, v.size() - 1);
    return v[i] + (pos - i) * (v[j] - v[i]);
  };
  return {at(0.025), at(0.975)};
}

double BootstrapPValue(const std::vector<double>& d) {
  if (d.empty()) return kNaN;
  size_t le = 0, ge = 0;
  for (double x : d) {
    le += x <= 0;
    ge += x >= 0;
  }
  return std::min(1.0, 2.0 * static_cast<double>(std::min(le, ge)) / d.size());
}

double McNemarExactP(int b, int c) {
  const int n = b + c;
  if (n == 0) return 1.0;
  const int k = std::min(b, c);
  // P(X <= k), X ~ Binomial(n, 1/2), summed in log space (n can be thousands).
  const double log_half_n = n * std::log(0.5);
  double sum = 0;
  for (int i = 0; i <= k; ++i)
    sum += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) +
                    log_half_n);
  return std::min(1.0, 2.0 * sum);
}

McNemarResult McNemarExact(const std::vector<bool>& a, const std::vector<bool>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("McNemarExact: different pair counts");
  McNemarResult r;
  for (size_t i = 0; i < a.size(); ++i) {
    r.only_a += a[i] && !b[i];
    r.only_b += !a[i] && b[i];
  }
  r.p = McNemarExactP(r.only_a, r.only_b);
  return r;
}

}  // namespace grop::reports
