// Statistics for reports: stratified bootstrap intervals and paired tests.
//
// Bootstrap (Efron & Tibshirani, "An Introduction to the Bootstrap", 1993, ch. 13: percentile
// intervals): pairs are resampled with replacement; for per-object lists within each object
// (a stratified bootstrap, so every resample keeps the list's objects and their sizes), and the
// list's headline figures are recomputed the way eval.h computes them (per-object lists: the
// unweighted mean over objects of each figure). The 95% interval is the 2.5th and 97.5th
// percentile of the resampled figures.
//
// The draws depend only on the seed and the strata sizes, never on the method: every method on
// one list sees the same resamples, which makes the differences of two methods' resampled figures
// a paired bootstrap of their difference.
//
// McNemar's test (McNemar, Psychometrika 12(2), 1947), exact form: of the pairs where exactly one
// of two methods succeeds, b favour A and c favour B; under "no difference" b ~ Binomial(b + c,
// 1/2), and the two-sided p-value is min(1, 2 P(X <= min(b, c))).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "grop/pair_list.h"

namespace grop::reports {

// "No value": an empty sample's figures, a bin without pairs (printed as empty cells).
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The figures a leaderboard reports for one list, in eval.h's units (degrees, percent).
struct Figures {
  double mean_err_deg = 0, median_err_deg = 0, acc15_pct = 0, acc30_pct = 0;
};

struct Interval {
  double lo = 0, hi = 0;
};

// Indices of a list's pairs, one group per object for per-object lists, else one group.
// Groups are in Objects() order; indices in list order.
std::vector<std::vector<int>> StrataOf(const PairList& list);

// The figures of per-pair errors `err_deg` (indexed like the list) over `strata`: per stratum,
// then the unweighted mean over strata. Equal to Evaluate()'s overall figures for StrataOf(list).
Figures FiguresOf(const std::vector<double>& err_deg, const std::vector<std::vector<int>>& strata);

// `resamples` bootstrap replicates of FiguresOf. Replicate b draws from Rng(seed, "bootstrap/b"),
// stratum by stratum, so the draws are the same for every `err_deg` of the same strata.
std::vector<Figures> BootstrapFigures(const std::vector<double>& err_deg,
                                      const std::vector<std::vector<int>>& strata, uint64_t seed,
                                      int resamples);

// The 2.5th and 97.5th percentiles (linear interpolation between order statistics).
// NaN..NaN for an empty input.
Interval Percentile95(std::vector<double> values);

// Two-sided bootstrap p-value of "the difference is zero" from replicated differences:
// min(1, 2 min(#(d <= 0), #(d >= 0)) / B). 1 when every replicate is 0.
double BootstrapPValue(const std::vector<double>& differences);

struct McNemarResult {
  int only_a = 0;  // pairs where A succeeds and B does not (b)
  int only_b = 0;  // pairs where B succeeds and A does not (c)
  double p = 1.0;  // exact two-sided p-value; 1 when there are no discordant pairs
};
// Exact McNemar test of two methods' per-pair successes (same pairs, same order).
McNemarResult McNemarExact(const std::vector<bool>& success_a, const std::vector<bool>& success_b);
// The exact two-sided binomial p-value used above, for b and c discordant pairs.
double McNemarExactP(int b, int c);

}  // namespace grop::reports
