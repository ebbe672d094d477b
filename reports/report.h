// `grop report`: leaderboards, paper tables, significance, robustness curves and an HTML page.
//
// BuildReport computes everything from loaded inputs (inputs.h); WriteReport writes it to a folder:
//   leaderboard.csv / .md / .tex   one row per (method with options, pair list)
//   per_object.csv                 per-object figures of per-object lists (also in .md and .tex)
//   significance.csv               every two methods on the same list: paired tests
//   curves/*.csv                   the numbers behind every plot
//   plots/*.svg, *.png, *.gp       robustness curves drawn by gnuplot (the .gp script included)
//   index.html                     a self-contained page: tables, plots (inline), provenance
//   gallery.html, gallery/*/*.png  with options.gallery: the qualitative figure (gallery.h)
// The same inputs, seed and resample count give byte-identical files; the only times in them are
// the runs' own start and end times from their provenance. Every file is written atomically.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "reports/gallery.h"
#include "reports/inputs.h"
#include "reports/stats.h"

namespace grop::reports {

struct ReportOptions {
  uint64_t seed = 1;     // bootstrap seed; a list's draws derive from it and the list's sha256
  int bootstrap = 1000;  // bootstrap resamples per run; > 0
  double alpha = 0.05;   // significance level of the paired tests (not corrected for multiplicity)
  double angle_bin_deg = 10;            // bin width of the ground-truth angle curve, degrees
  bool plots = true;                    // false: skip gnuplot (no plots/; the page says so)
  int gallery = 0;                      // pairs per gallery category (gallery.h); 0: no gallery
  int gallery_size = kGalleryCropSize;  // gallery panel side, pixels
  void Check() const;                   // throws UsageError
};

struct Estimate {
  double value = 0;  // point estimate (eval.h's figure)
  Interval ci;       // 95% bootstrap percentile interval
};

struct LeaderboardRow {
  int run = -1;  // index into Inputs::runs
  int n = 0, failures = 0, fallbacks = 0;
  Estimate mean_err_deg, median_err_deg, acc15_pct, acc30_pct;
  double mean_time_s = 0, median_time_s = 0;  // per pair; NaN when the results give no times
  // The runner's worker threads behind those times (ThreadsText): "2", or "1+2" when the rows
  // were written by sessions with different counts; "" without provenance.
  std::string threads;
  // Acc@30 compared with the list's best method: "best", or the McNemar p-value of the gap
  // ("p=0.003"), marked "n.s." when it is not significant at alpha.
  std::string acc30_vs_best;
};

// A paired comparison of two methods (a, b: indices into Inputs::runs) on the same list.
// Differences are a minus b; intervals and the mean-error p-value from the paired bootstrap.
struct Comparison {
  int a = -1, b = -1;
  McNemarResult acc15, acc30;  // McNemar on per-pair success (error strictly below 15 / 30)
  Estimate d_acc15_pct, d_acc30_pct, d_mean_err_deg;
  double p_mean_err = 1;  // paired-bootstrap p-value of the mean-error difference
};

// Acc@30 of the pairs whose value of a per-pair quantity (the ground-truth angle, the visible
// fraction) lies in [lo, hi); the last bin of a curve includes its upper end.
struct CurveBin {
  double lo = 0, hi = 0;
  int count = 0;                  // pairs of the list in the bin (same for every method)
  std::vector<double> acc30_pct;  // per row of the section; NaN for an empty bin
};

// The threads behind a results file's times, from its provenance: per session that wrote rows
// (`sessions[]`, weighted by `rows_written`), its workers (`threads`) times the method's own
// `threads` option when that is set (> 0), else the run's `thread_budget` (an internally parallel
// method runs one worker on the whole budget; sessions before December 23 lack it: their workers
// then); the distinct counts, the most rows first (ties: fewer first), joined by "+"; the
// top-level figures when no session wrote a row; "" without provenance. Times per pair are
// comparable only between equal counts.
std::string ThreadsText(const std::optional<Json>& provenance);

struct ListSection {
  int list = -1;                        // index into Inputs::lists
  std::vector<LeaderboardRow> rows;     // ranked by Acc@30 (desc), then mean error, then label
  std::vector<Comparison> comparisons;  // every two rows, in row order
  std::vector<CurveBin> angle_bins;     // against the ground-truth angle (degrees), pooled per bin
  // Against the pair's visible fraction (PairVisibleFraction, grop/pair_stats.h: the smaller of
  // its two views' BOP visib_fract, which the lmo lists record per view), in bins of 0.1 from 0
  // to 1: how occlusion costs each method.
  // Empty for lists whose views do not all record it (renders: always fully visible).
  std::vector<CurveBin> visib_bins;
};

// Lists that are box-jitter variants of each other: the same pair ids (and objects and ground
// truths), different protocol jitter levels (JitterLevel).
struct JitterFamily {
  std::string name;                 // the name of its lowest-level list
  std::vector<int> lists;           // indices into Inputs::lists, by increasing level
  std::vector<double> levels;       // the lists' jitter levels
  std::vector<std::string> keys;    // methods (Run::key) with results on at least two levels
  std::vector<std::string> labels;  // their labels
  // acc30[m][l]: the method's Acc@30 estimate on lists[l]; value NaN when it has no results there.
  std::vector<std::vector<Estimate>> acc30;
};

// The box-jitter level of a list: protocol.jitter (a number, or an object with "level" or
// "noise"), else protocol.box_jitter, protocol.jitter_level or protocol.bbox_noise; 0 if none.
double JitterLevel(const PairList& list);

struct Report {
  Inputs inputs;
  ReportOptions options;
  std::vector<ListSection> sections;  // one per list, in Inputs::lists order
  std::vector<JitterFamily> jitter_families;
  std::vector<std::string> method_keys;  // every Run::key, sorted: index = colour
  std::vector<GallerySection> gallery;   // with options.gallery: one per list with results
};

// With options.gallery, reads the images the gallery draws (an IoError naming a missing one).
Report BuildReport(Inputs inputs, const ReportOptions& options);

// The text files, as they are written (exposed for tests).
std::string LeaderboardCsv(const Report& r);
std::string LeaderboardMarkdown(const Report& r);
std::string LeaderboardLatex(const Report& r);
std::string PerObjectCsv(const Report& r);
std::string SignificanceCsv(const Report& r);

// Writes every output into `out` (created if missing). Returns the paths written, relative to out.
std::vector<std::string> WriteReport(const Report& r, const std::filesystem::path& out);

}  // namespace grop::reports
