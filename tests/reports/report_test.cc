// Tests of grop_reports: numbers a person can check by hand, determinism, errors, and the page in
// a real headless browser.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/pair_stats.h"
#include "grop/results.h"
#include "reports/curves.h"
#include "reports/inputs.h"
#include "reports/report.h"
#include "reports/stats.h"
#include "reports/text.h"
#include "test_util.h"

namespace grop::reports {
namespace {

namespace fs = std::filesystem;
using testing::MakeSyntheticPairList;
using testing::RunGrop;
using testing::TempDir;

constexpr double kFail = -1;  // an error row (scored as the identity, a failure)

// A prediction exactly `deg` degrees away from the pair's ground truth.
Mat3 Off(const Pair& p, double deg) {
  return p.R_gt * RotY(RadFromDeg(deg));
}

fs::path WriteList(const fs::path& dir, PairList list) {
  const fs::path path = dir / (list.name + ".json");
  WritePairList(path, list);
  return path;
}

// A results file with one row per pair (errors in degrees; kFail: an error row) and its provenance.
fs::path WriteRun(const fs::path& dir, const std::string& file, const PairList& list,
                  const fs::path& list_path, const std::string& method,
                  const std::vector<double>& err_deg, Json options = Json::object(),
                  double time_s = 0.25) {
  const fs::path path = dir / (file + ".csv");
  {
    ResultsAppender out(path);
    for (size_t i = 0; i < err_deg.size(); ++i) {
      ResultRow row;
      row.pair_id = list.pairs[i].id;
      row.time_s = time_s;
      if (err_deg[i] == kFail) {
        row.status = Status::kError;
        row.message = "gave up";
      } else {
        row.R = Off(list.pairs[i], err_deg[i]);
      }
      out.Append(row);
    }
  }
  Json prov = {{"method", {{"name", method}, {"options", options}}},
               {"pairs", {{"name", list.name}, {"sha256", list.sha256}, {"path", list_path}}},
               {"grop_version", "0.1.0"},
               {"git_revision", "abc123"},
               {"machine", {{"hostname", "test-host"}, {"cpu", "test cpu"}, {"logical_cores", 2}}},
               {"threads", 1},
               {"start_time", "2026-01-01T00:00:00Z"},
               {"end_time", "2026-01-01T00:01:00Z"}};
  WriteFileAtomic(ProvenancePath(path), prov.dump(2));
  return path;
}

PairList Named(PairList l, const std::string& name) {
  l.name = name;
  return l;
}

std::vector<double> Repeat(std::vector<double> pattern, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(pattern[i % pattern.size()]);
  return v;
}

ReportOptions Fast(int bootstrap = 200) {
  ReportOptions o;
  o.bootstrap = bootstrap;
  o.seed = 7;
  o.plots = false;
  return o;
}

std::vector<std::string> CsvLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);) lines.push_back(l);
  return lines;
}

std::vector<std::string> Split(const std::string& line) {  // RFC 4180
  std::vector<std::string> f;
  std::string cur;
  bool q = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (q && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      cur += '"';
      ++i;
    } else if (c == '"') {
      q = !q;
    } else if (c == ',' && !q) {
      f.push_back(std::exchange(cur, ""));
    } else {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

// leaderboard.csv as maps of column -> value.
std::vector<std::map<std::string, std::string>> CsvRows(const std::string& text) {
  const auto lines = CsvLines(text);
  const auto head = Split(lines.at(0));
  std::vector<std::map<std::string, std::string>> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const auto f = Split(lines[i]);
    std::map<std::string, std::string> m;
    for (size_t k = 0; k < head.size() && k < f.size(); ++k) m[head[k]] = f[k];
    rows.push_back(m);
  }
  return rows;
}

TEST(Stats, McNemarHandCases) {
  // b = 1, c = 5: 2 * P(X <= 1), X ~ Bin(6, 1/2) = 2 * (1 + 6) / 64.
  EXPECT_NEAR(McNemarExactP(1, 5), 14.0 / 64, 1e-12);
  EXPECT_NEAR(McNemarExactP(5, 1), 14.0 / 64, 1e-12);
  EXPECT_NEAR(McNemarExactP(0, 6), 2.0 / 64, 1e-12);
  EXPECT_DOUBLE_EQ(McNemarExactP(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(McNemarExactP(3, 3), 1.0);
  // Large counts stay finite and tiny.
  EXPECT_LT(McNemarExactP(100, 400), 1e-40);
  const McNemarResult r =
      McNemarExact({true, true, false, false, true}, {true, false, true, true, true});
  EXPECT_EQ(r.only_a, 1);
  EXPECT_EQ(r.only_b, 2);
  EXPECT_NEAR(r.p, 1.0, 1e-12);  // 2 * (1 + 3) / 8 = 1
}

TEST(Stats, PercentileAndBootstrapP) {
  std::vector<double> v;
  for (int i = 0; i <= 100; ++i) v.push_back(i);
  const Interval ci = Percentile95(v);
  EXPECT_DOUBLE_EQ(ci.lo, 2.5);
  EXPECT_DOUBLE_EQ(ci.hi, 97.5);
  EXPECT_DOUBLE_EQ(BootstrapPValue({0, 0, 0}), 1.0);
  EXPECT_DOUBLE_EQ(BootstrapPValue({1, 2, 3, 4}), 0.0);
  EXPECT_DOUBLE_EQ(BootstrapPValue({-1, 1, 2, 3}), 0.5);
}

TEST(Stats, BootstrapIsDeterministicContainsThePointAndShrinksWithN) {
  auto width = [](int n, uint64_t seed, Interval* out) {
    const PairList list = MakeSyntheticPairList(n, {"a"}, 3);
    std::vector<double> err;
    for (int i = 0; i < n; ++i) err.push_back((i * 37) % 61);  // 0..60, spread evenly
    const auto strata = StrataOf(list);
    const Figures point = FiguresOf(err, strata);
    const auto boots = BootstrapFigures(err, strata, seed, 500);
    std::vector<double> acc;
    for (const auto& b : boots) acc.push_back(b.acc30_pct);
    const Interval ci = Percentile95(acc);
    EXPECT_LE(ci.lo, point.acc30_pct);
    EXPECT_GE(ci.hi, point.acc30_pct);
    *out = ci;
    return ci.hi - ci.lo;
  };
  Interval a, b, c;
  const double w_small = width(60, 11, &a);
  width(60, 11, &b);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  const double w_large = width(1500, 11, &c);
  EXPECT_LT(w_large, 0.5 * w_small);
}

TEST(Stats, PerObjectListsResampleWithinObjects) {
  // Object a: errors 10, 10, 10; object b: one error of 50. Resampling within objects keeps the
  // per-object mean at (10 + 50) / 2 = 30 exactly; resampling the pooled pairs would not.
  PairList list = MakeSyntheticPairList(4, {"a"}, 4, Averaging::kPerObject);
  list.pairs[3].object = "b";
  const std::vector<double> err = {10, 10, 10, 50};
  const auto strata = StrataOf(list);
  ASSERT_EQ(strata.size(), 2u);
  EXPECT_DOUBLE_EQ(FiguresOf(err, strata).mean_err_deg, 30);
  for (const Figures& f : BootstrapFigures(err, strata, 5, 300)) {
    EXPECT_DOUBLE_EQ(f.mean_err_deg, 30);
    EXPECT_DOUBLE_EQ(f.acc30_pct, 50);
  }
  list.averaging = Averaging::kPooled;
  bool varied = false;
  for (const Figures& f : BootstrapFigures(err, StrataOf(list), 5, 300))
    varied |= f.mean_err_deg != 20;
  EXPECT_TRUE(varied);
}

TEST(Report, HandCheckedLeaderboardEqualsGropEval) {
  TempDir dir;
  const PairList list = Named(MakeSyntheticPairList(10, {"a", "b"}, 21), "hand");
  const fs::path lp = WriteList(dir.path(), list);
  // A: 5, 10, 20, 40, 100, 5, 10, 20, 40, error -> Acc@15 40%, Acc@30 60%, 1 failure.
  const auto a = WriteRun(dir.path(), "a", list, lp, "alpha",
                          {5, 10, 20, 40, 100, 5, 10, 20, 40, kFail}, {{"k", 3}});
  const auto b = WriteRun(dir.path(), "b", list, lp, "beta", Repeat({50}, 10));
  Report r = BuildReport(LoadInputs({a, b}, {}), Fast());
  ASSERT_EQ(r.sections.size(), 1u);
  const auto& rows = r.sections[0].rows;
  ASSERT_EQ(rows.size(), 2u);
  const reports::Run& ra = r.inputs.runs[rows[0].run];
  EXPECT_EQ(ra.label, "alpha");  // the only alpha run: no options to tell apart
  EXPECT_EQ(rows[0].n, 10);
  EXPECT_EQ(rows[0].failures, 1);
  EXPECT_DOUBLE_EQ(rows[0].acc15_pct.value, 40);
  EXPECT_DOUBLE_EQ(rows[0].acc30_pct.value, 60);
  const double fail_err = list.pairs[9].angle_deg;
  EXPECT_NEAR(rows[0].mean_err_deg.value, (250 + fail_err) / 10, 1e-6);
  EXPECT_NEAR(rows[0].median_err_deg.value, 20, 1e-6);
  EXPECT_NEAR(rows[0].mean_time_s, 0.25, 1e-12);
  EXPECT_NEAR(rows[0].median_time_s, 0.25, 1e-12);
  EXPECT_EQ(rows[0].acc30_vs_best, "best");
  EXPECT_DOUBLE_EQ(rows[1].acc30_pct.value, 0);
  // A succeeds at 30 on 6 pairs where B never does: McNemar 2 * (1/2)^6.
  ASSERT_EQ(r.sections[0].comparisons.size(), 1u);
  EXPECT_EQ(r.sections[0].comparisons[0].acc30.only_a, 6);
  EXPECT_NEAR(r.sections[0].comparisons[0].acc30.p, 2.0 / 64, 1e-12);
  EXPECT_EQ(rows[1].acc30_vs_best.rfind("p=0.031", 0), 0u) << rows[1].acc30_vs_best;

  // The CSV carries the same numbers as `grop eval --json`.
  const auto csv = CsvRows(LeaderboardCsv(r));
  ASSERT_EQ(csv.size(), 2u);
  const auto ev = RunGrop({"eval", "--pairs", lp.string(), "--results", a.string(), "--json"});
  ASSERT_EQ(ev.exit_code, 0) << ev.err;
  const Json j = Json::parse(ev.out);
  EXPECT_EQ(csv[0].at("method"), "alpha");
  EXPECT_EQ(csv[0].at("options"), "{\"k\":3}");
  EXPECT_EQ(std::stoi(csv[0].at("n")), j["n"].get<int>());
  EXPECT_EQ(std::stoi(csv[0].at("failures")), j["failures"].get<int>());
  for (const char* k : {"mean_err_deg", "median_err_deg", "acc15_pct", "acc30_pct"})
    EXPECT_NEAR(std::stod(csv[0].at(k)), j[k].get<double>(), 1e-4) << k;
  for (const char* k : {"mean_err", "median_err", "acc15", "acc30"}) {
    const double v = std::stod(csv[0].at(std::string(k) + (k[0] == 'a' ? "_pct" : "_deg")));
    EXPECT_LE(std::stod(csv[0].at(std::string(k) + "_lo")), v + 1e-9) << k;
    EXPECT_GE(std::stod(csv[0].at(std::string(k) + "_hi")), v - 1e-9) << k;
  }
}

// The times per pair are only comparable at equal thread counts, so the leaderboard says which
// counts wrote each file's rows: one count, or several joined by "+" with the most rows first;
// sessions that wrote nothing do not count, and without them the top-level count is used; a
// method that runs as one parallel worker counts the run's budget or its own threads option.
TEST(Report, ThreadsNameTheSessionsThatWroteTheRows) {
  auto prov = [](const std::vector<std::pair<int, int>>& sessions) {
    Json s = Json::array();
    for (const auto& [threads, rows] : sessions)
      s.push_back({{"threads", threads}, {"rows_written", rows}});
    return std::optional<Json>(Json{{"threads", 8}, {"sessions", s}});
  };
  EXPECT_EQ(ThreadsText(prov({{2, 100}})), "2");
  EXPECT_EQ(ThreadsText(prov({{1, 1570}, {1, 82}, {2, 6466}})), "2+1");
  EXPECT_EQ(ThreadsText(prov({{2, 10}, {1, 10}})), "1+2");  // a tie: fewer threads first
  EXPECT_EQ(ThreadsText(prov({{4, 0}, {1, 5}})), "1");      // a session that wrote no row
  EXPECT_EQ(ThreadsText(prov({})), "8");
  // One parallel worker spends the run's budget, or its own threads option when that is set; a
  // method of several workers with one thread each has as many threads as workers.
  Json parallel = {
      {"threads", 1},
      {"sessions", Json::array({{{"threads", 1}, {"thread_budget", 2}, {"rows_written", 5}}})},
      {"method", {{"options", {{"threads", 0}}}}}};
  EXPECT_EQ(ThreadsText(parallel), "2");
  parallel["method"]["options"]["threads"] = 3;
  EXPECT_EQ(ThreadsText(parallel), "3");
  parallel["sessions"][0]["threads"] = 2;
  parallel["method"]["options"]["threads"] = 1;
  EXPECT_EQ(ThreadsText(parallel), "2");
  EXPECT_EQ(ThreadsText(std::nullopt), "");
  EXPECT_EQ(ThreadsText(Json{{"sessions", "not a list"}}), "");

  // In the tables: the CSV's threads column and the Markdown's Threads column.
  TempDir dir;
  const PairList list = Named(MakeSyntheticPairList(4, {"a"}, 41), "threads");
  const fs::path lp = WriteList(dir.path(), list);
  const auto a = WriteRun(dir.path(), "a", list, lp, "m", Repeat({5}, 4));
  Json p = Json::parse(ReadFile(ProvenancePath(a)));
  p["sessions"] =
      Json::array({{{"threads", 1}, {"rows_written", 3}}, {{"threads", 2}, {"rows_written", 1}}});
  WriteFileAtomic(ProvenancePath(a), p.dump());
  const Report r = BuildReport(LoadInputs({a}, {}), Fast());
  const auto csv = CsvRows(LeaderboardCsv(r));
  ASSERT_EQ(csv.size(), 1u);
  EXPECT_EQ(csv[0].at("threads"), "1+2");
  EXPECT_NE(LeaderboardMarkdown(r).find("| Threads |"), std::string::npos);
  EXPECT_NE(LeaderboardMarkdown(r).find("| 1+2 |"), std::string::npos);
}

TEST(Report, LabelsNameTheOptionsThatTellRunsApart) {
  TempDir dir;
  const PairList list = Named(MakeSyntheticPairList(4, {"a"}, 40), "labels");
  const fs::path lp = WriteList(dir.path(), list);
  const auto a = WriteRun(dir.path(), "a", list, lp, "m", Repeat({5}, 4), {{"d", 1}, {"h", 2}});
  const auto b = WriteRun(dir.path(), "b", list, lp, "m", Repeat({5}, 4), {{"d", 1}, {"h", 3}});
  const auto c = WriteRun(dir.path(), "c", list, lp, "other", Repeat({5}, 4), {{"d", 1}});
  const Inputs in = LoadInputs({a, b, c}, {});
  ASSERT_EQ(in.runs.size(), 3u);
  EXPECT_EQ(in.runs[0].label, "m (h=2)");
  EXPECT_EQ(in.runs[1].label, "m (h=3)");
  EXPECT_EQ(in.runs[2].label, "other");
}

// A run whose provenance predates an option (a lacks "s") takes the method's default for it when
// the caller knows it, so that it is labelled and keyed as the run that records that default;
// an unknown default leaves "(unset)", and a recorded value other than the default still shows.
TEST(Report, AnOptionOlderResultsLackTakesTheMethodsDefault) {
  TempDir dir;
  const PairList list = Named(MakeSyntheticPairList(4, {"a"}, 41), "defaults");
  const fs::path lp = WriteList(dir.path(), list);
  const auto a = WriteRun(dir.path(), "a", list, lp, "m", Repeat({5}, 4), {{"h", 2}});
  const auto b = WriteRun(dir.path(), "b", list, lp, "m", Repeat({5}, 4), {{"h", 3}, {"s", false}});
  const auto c = WriteRun(dir.path(), "c", list, lp, "m", Repeat({5}, 4), {{"h", 4}, {"s", true}});
  int asked = 0;
  const OptionDefaultFn defaults = [&](const std::string& method,
                                       const std::string& option) -> std::optional<Json> {
    ++asked;
    if (method == "m" && option == "s") return Json(false);
    return std::nullopt;
  };
  const Inputs known = LoadInputs({a, b}, {}, defaults);
  EXPECT_EQ(asked, 1);  // only for the option a lacks
  ASSERT_EQ(known.runs.size(), 2u);
  EXPECT_EQ(known.runs[0].label, "m (h=2)");
  EXPECT_EQ(known.runs[1].label, "m (h=3)");
  EXPECT_EQ(known.runs[0].options.value("s", true), false);
  const Inputs shown = LoadInputs({a, c}, {}, defaults);
  EXPECT_EQ(shown.runs[0].label, "m (h=2, s=false)");
  EXPECT_EQ(shown.runs[1].label, "m (h=4, s=true)");
  const Inputs unknown = LoadInputs({a, b}, {});
  EXPECT_EQ(unknown.runs[0].label, "m (h=2, s=(unset))");
  // Through the program, the defaults come from the method registry: `random`'s delay_ms is 0.
  const auto old = WriteRun(dir.path(), "old", list, lp, "random", Repeat({5}, 4), {{"seed", 0}});
  const auto now = WriteRun(dir.path(), "now", list, lp, "random", Repeat({5}, 4),
                            {{"seed", 1}, {"delay_ms", 0}});
  const fs::path out = dir / "report";
  const auto cli = RunGrop({"report", "--no-plots", "--bootstrap", "50", "--out", out.string(),
                            "--results", old.string(), now.string()});
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  const std::string md = ReadFile(out / "leaderboard.md");
  EXPECT_NE(md.find("random (seed=0)"), std::string::npos) << md;
  EXPECT_NE(md.find("random (seed=1)"), std::string::npos) << md;
  EXPECT_EQ(md.find("unset"), std::string::npos) << md;
}

TEST(Report, IdenticalResultsShowNoDifference) {
  TempDir dir;
  const PairList list = Named(MakeSyntheticPairList(40, {"a"}, 22), "same");
  const fs::path lp = WriteList(dir.path(), list);
  const auto errs = Repeat({3, 12, 25, 70}, 40);
  const auto a = WriteRun(dir.path(), "a", list, lp, "m1", errs);
  const auto b = WriteRun(dir.path(), "b", list, lp, "m2", errs);
  const Report r = BuildReport(LoadInputs({a, b}, {}), Fast());
  const Comparison& c = r.sections[0].comparisons.at(0);
  EXPECT_EQ(c.acc30.only_a + c.acc30.only_b + c.acc15.only_a + c.acc15.only_b, 0);
  EXPECT_DOUBLE_EQ(c.acc30.p, 1);
  EXPECT_DOUBLE_EQ(c.d_mean_err_deg.value, 0);
  EXPECT_DOUBLE_EQ(c.d_mean_err_deg.ci.lo, 0);
  EXPECT_DOUBLE_EQ(c.d_mean_err_deg.ci.hi, 0);
  EXPECT_DOUBLE_EQ(c.p_mean_err, 1);
  EXPECT_NE(SignificanceCsv(r).find(",none\n"), std::string::npos);
  EXPECT_EQ(r.sections[0].rows[1].acc30_vs_best, "n.s. p=1");
}

TEST(Report, LatexAndMarkdownBoldTheBestPerColumn) {
  TempDir dir;
  const PairList list = Named(MakeSyntheticPairList(4, {"a"}, 23), "lm_test");
  const fs::path lp = WriteList(dir.path(), list);
  // good: mean 10, median 10, Acc@15 100, Acc@30 100; fast: worse errors, faster.
  const auto a = WriteRun(dir.path(), "good", list, lp, "good", {10, 10, 10, 10}, {}, 2.0);
  const auto b = WriteRun(dir.path(), "fast", list, lp, "fast_one", {20, 20, 20, 60}, {}, 0.5);
  const Report r = BuildReport(LoadInputs({a, b}, {}), Fast());
  const std::string tex = LeaderboardLatex(r);
  EXPECT_NE(tex.find("\\toprule"), std::string::npos);
  EXPECT_NE(tex.find("\\bottomrule"), std::string::npos);
  EXPECT_NE(tex.find("lm\\_test"), std::string::npos);
  EXPECT_NE(tex.find("fast\\_one"), std::string::npos);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(tex, m, std::regex("\ngood & ([^\n]*)\\\\\\\\")));
  const std::string good = m[1];
  EXPECT_NE(good.find("\\textbf{10.0} {\\scriptsize [10.0, 10.0]} & \\textbf{10.0}"),
            std::string::npos)
      << good;
  EXPECT_NE(good.find("\\textbf{100.0}"), std::string::npos);
  EXPECT_EQ(good.find("\\textbf{2}"), std::string::npos);  // slower: not bold
  ASSERT_TRUE(std::regex_search(tex, m, std::regex("\nfast\\\\_one & ([^\n]*)\\\\\\\\")));
  const std::string fast = m[1];
  EXPECT_NE(fast.find("\\textbf{0.5}"), std::string::npos) << fast;
  EXPECT_EQ(fast.find("\\textbf{2"), std::string::npos) << fast;
  const std::string md = LeaderboardMarkdown(r);
  EXPECT_NE(md.find("| good | 4 | 0 | 0 | **10.0** [10.0, 10.0] |"), std::string::npos) << md;
}

TEST(Report, PerObjectTables) {
  TempDir dir;
  const PairList list =
      Named(MakeSyntheticPairList(6, {"cat", "duck"}, 24, Averaging::kPerObject), "lm");
  const fs::path lp = WriteList(dir.path(), list);
  // cat: pairs 0, 2, 4; duck: 1, 3, 5.
  const auto a = WriteRun(dir.path(), "a", list, lp, "m", {10, 40, 10, 40, 10, 40});
  const Report r = BuildReport(LoadInputs({a}, {}), Fast());
  const auto rows = CsvRows(PerObjectCsv(r));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("object"), "cat");
  EXPECT_EQ(rows[0].at("acc30_pct"), "100.0000");
  EXPECT_EQ(rows[1].at("object"), "duck");
  EXPECT_EQ(rows[1].at("acc30_pct"), "0.0000");
  EXPECT_DOUBLE_EQ(r.sections[0].rows[0].acc30_pct.value, 50);
  // Within-object resampling: every resample has Acc@30 (100 + 0) / 2.
  EXPECT_DOUBLE_EQ(r.sections[0].rows[0].acc30_pct.ci.lo, 50);
  EXPECT_DOUBLE_EQ(r.sections[0].rows[0].acc30_pct.ci.hi, 50);
  const std::string md = LeaderboardMarkdown(r);
  EXPECT_NE(md.find("### Per object: Acc@30 (%) (lm)"), std::string::npos);
  EXPECT_NE(md.find("| m | 100.0 | 0.0 | 50.0 |"), std::string::npos) << md;
  EXPECT_NE(LeaderboardLatex(r).find("per-object"), std::string::npos);
}

// Lists whose views record BOP's visib_fract (lmo) get Acc@30 against the pair's visible
// fraction (the smaller of its two views'), in bins of 0.1 whose edges hold exactly (0.7 is in
// [0.7, 0.8), not below it; 1.0 in the last bin), and a figure of it; other lists get neither.
TEST(Report, VisibleFractionBinsTakeEachPairsLessVisibleViewAndHoldTheirEdges) {
  TempDir dir;
  PairList list = Named(MakeSyntheticPairList(6, {"a"}, 25), "occluded");
  const std::vector<std::pair<double, double>> visib = {{0.7, 0.9},  {1.0, 0.75}, {1.0, 1.0},
                                                        {0.05, 0.3}, {0.3, 0.31}, {0.0, 1.0}};
  for (size_t i = 0; i < list.pairs.size(); ++i) {
    list.pairs[i].reference.extra["visib_fract"] = visib[i].first;
    list.pairs[i].query.extra["visib_fract"] = visib[i].second;
  }
  const fs::path lp = WriteList(dir.path(), list);
  list = ReadPairList(lp);  // with its sha256, which the extras changed
  // Errors: pairs 0, 2, 4 within 30 degrees.
  const auto a = WriteRun(dir.path(), "a", list, lp, "m", {5, 50, 5, 50, 5, 50});
  const Report r = BuildReport(LoadInputs({a}, {}), Fast());
  EXPECT_DOUBLE_EQ(PairVisibleFraction(r.inputs.lists[0].pairs[1]), 0.75);
  const auto& bins = r.sections[0].visib_bins;
  ASSERT_EQ(bins.size(), 10u);
  // Bins: 0.0 -> 0 (pairs 3 via 0.05, 5); 0.3 -> 3 (pair 4); 0.7 -> 7 (pairs 0, 1); 1.0 -> 9.
  const std::vector<int> count = {2, 0, 0, 1, 0, 0, 0, 2, 0, 1};
  const std::vector<double> acc = {0, kNaN, kNaN, 100, kNaN, kNaN, kNaN, 50, kNaN, 100};
  for (int k = 0; k < 10; ++k) {
    EXPECT_NEAR(bins[k].lo, 0.1 * k, 1e-12) << k;
    EXPECT_EQ(bins[k].count, count[k]) << k;
    if (count[k])
      EXPECT_DOUBLE_EQ(bins[k].acc30_pct[0], acc[k]) << k;
    else
      EXPECT_TRUE(std::isnan(bins[k].acc30_pct[0])) << k;
  }
  EXPECT_DOUBLE_EQ(bins[9].hi, 1.0);
  const auto figs = MakeFigures(r);
  ASSERT_EQ(figs.size(), 3u);  // angle, visibility, CDF
  EXPECT_EQ(figs[1].plot.name, "visibility-occluded");
  const auto csv = CsvRows(figs[1].csv);
  ASSERT_EQ(csv.size(), 10u);
  EXPECT_EQ(csv[7].at("count"), "2");
  EXPECT_EQ(csv[7].at("acc30_pct m"), "50.0000");

  // One view without visib_fract: no curve.
  list.pairs[2].query.extra.erase("visib_fract");
  list.name = "partly";
  const fs::path lp2 = WriteList(dir.path(), list);
  list = ReadPairList(lp2);
  const auto b = WriteRun(dir.path(), "b", list, lp2, "m", {5, 50, 5, 50, 5, 50});
  const Report r2 = BuildReport(LoadInputs({b}, {}), Fast());
  EXPECT_TRUE(r2.sections[0].visib_bins.empty());
  EXPECT_EQ(MakeFigures(r2).size(), 2u);
}

TEST(Report, AngleBinCountsSumToNAndMatchByHand) {
  TempDir dir;
  PairList list = Named(MakeSyntheticPairList(30, {"a"}, 25), "angles");
  const fs::path lp = WriteList(dir.path(), list);
  const auto a = WriteRun(dir.path(), "a", list, lp, "m", Repeat({5, 50}, 30));
  const Report r = BuildReport(LoadInputs({a}, {}), Fast());
  const auto& bins = r.sections[0].angle_bins;
  ASSERT_EQ(bins.size(), 18u);
  std::vector<int> hand(18, 0), hits(18, 0);
  for (size_t i = 0; i < list.pairs.size(); ++i) {
    const int k = std::min(17, static_cast<int>(list.pairs[i].angle_deg / 10));
    ++hand[k];
    hits[k] += i % 2 == 0;
  }
  int total = 0;
  for (int k = 0; k < 18; ++k) {
    EXPECT_EQ(bins[k].count, hand[k]) << k;
    EXPECT_DOUBLE_EQ(bins[k].lo, 10 * k);
    total += bins[k].count;
    if (hand[k])
      EXPECT_NEAR(bins[k].acc30_pct[0], 100.0 * hits[k] / hand[k], 1e-9);
    else
      EXPECT_TRUE(std::isnan(bins[k].acc30_pct[0]));
  }
  EXPECT_EQ(total, 30);
  const auto figs = MakeFigures(r);
  ASSERT_EQ(figs.size(), 2u);  // angle curve and CDF
  const auto csv = CsvRows(figs[0].csv);
  int csv_total = 0;
  for (const auto& row : csv) csv_total += std::stoi(row.at("count"));
  EXPECT_EQ(csv_total, 30);
  // CDF ends at 100%.
  const auto cdf = ErrorCdf(r.inputs.runs[0].eval);
  EXPECT_DOUBLE_EQ(cdf.back().y, 100);
  EXPECT_DOUBLE_EQ(cdf[20].y, 50);  // x = 10 degrees: the errors of 5
}

TEST(Report, JitterCurveFromVariants) {
  TempDir dir;
  const PairList base = MakeSyntheticPairList(20, {"a"}, 26);
  std::vector<fs::path> results;
  const double levels[] = {0.0, 0.1, 0.2};
  for (int v = 0; v < 3; ++v) {
    PairList l = base;
    l.name = "jit-" + std::to_string(v);
    l.protocol["jitter"] = levels[v];
    for (Pair& p : l.pairs) p.query.bbox.x += v;  // only the boxes change
    l.sha256 = CanonicalPairsSha256(PairsToJson(l.pairs));
    const fs::path lp = WriteList(dir.path(), l);
    // Method m gets 2 fewer pairs right per level: Acc@30 100, 90, 80.
    std::vector<double> err(20, 5);
    for (int k = 0; k < 2 * v; ++k) err[k] = 60;
    results.push_back(WriteRun(dir.path(), "m" + std::to_string(v), l, lp, "m", err));
  }
  // An unrelated list is not part of the family.
  const PairList other = Named(MakeSyntheticPairList(5, {"z"}, 27), "other");
  results.push_back(
      WriteRun(dir.path(), "o", other, WriteList(dir.path(), other), "m", Repeat({5}, 5)));
  const Report r = BuildReport(LoadInputs(results, {}), Fast());
  ASSERT_EQ(r.jitter_families.size(), 1u);
  const JitterFamily& f = r.jitter_families[0];
  EXPECT_EQ(f.name, "jit-0");
  EXPECT_EQ(f.levels, (std::vector<double>{0.0, 0.1, 0.2}));
  ASSERT_EQ(f.keys.size(), 1u);
  EXPECT_DOUBLE_EQ(f.acc30[0][0].value, 100);
  EXPECT_DOUBLE_EQ(f.acc30[0][1].value, 90);
  EXPECT_DOUBLE_EQ(f.acc30[0][2].value, 80);
  const auto figs = MakeFigures(r);
  EXPECT_EQ(figs.back().plot.name, "jitter-jit-0");
  EXPECT_NE(figs.back().csv.find("0.1000,jit-1,90.0000"), std::string::npos) << figs.back().csv;
}

TEST(Report, JitterLevelIsReadFromTheProtocol) {
  PairList l = MakeSyntheticPairList(1, {"a"}, 1);
  EXPECT_EQ(JitterLevel(l), 0);
  l.protocol["jitter"] = 0.15;
  EXPECT_EQ(JitterLevel(l), 0.15);
  l.protocol["jitter"] = {{"level", 0.25}};
  EXPECT_EQ(JitterLevel(l), 0.25);
  l.protocol.erase("jitter");
  l.protocol["box_jitter"] = 0.3;
  EXPECT_EQ(JitterLevel(l), 0.3);
}

TEST(Report, BadInputIsAClearError) {
  TempDir dir;
  const PairList list = Named(MakeSyntheticPairList(5, {"a"}, 28), "known");
  const fs::path lp = WriteList(dir.path(), list);
  // Results on an unknown list: provenance names a hash nobody gave, and no readable path.
  PairList ghost = Named(MakeSyntheticPairList(5, {"a"}, 29), "ghost");
  const auto g = WriteRun(dir.path(), "g", ghost, dir / "nowhere.json", "m", Repeat({5}, 5));
  try {
    LoadInputs({g}, {lp});
    FAIL() << "expected an error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("not given with --pairs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(ghost.sha256), std::string::npos) << e.what();
  }
  // Two different lists with the same name would mix in one table.
  const PairList twin = Named(MakeSyntheticPairList(5, {"a"}, 30), "known");
  const fs::path tdir = dir / "twin";
  fs::create_directories(tdir);
  const fs::path tp = WriteList(tdir, twin);
  const auto a = WriteRun(dir.path(), "a", list, lp, "m", Repeat({5}, 5));
  const auto t = WriteRun(tdir, "t", twin, tp, "m", Repeat({5}, 5));
  EXPECT_THROW(LoadInputs({a, t}, {}), FormatError);
  // Results rows from another list.
  const auto wrong = WriteRun(dir.path(), "w", list, lp, "w", Repeat({5}, 5));
  {
    ResultsAppender app(wrong);
    ResultRow row;
    row.pair_id = "not-a-pair";
    row.R = Mat3::Identity();
    app.Append(row);
  }
  EXPECT_THROW(LoadInputs({wrong}, {}), FormatError);
  // A pairs.path whose list has another hash.
  const auto moved = WriteRun(dir.path(), "moved", ghost, lp, "m", Repeat({5}, 5));
  try {
    LoadInputs({moved}, {});
    FAIL() << "expected an error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("another pair list"), std::string::npos) << e.what();
  }
  // The same method and options twice on one list.
  const auto a2 = WriteRun(dir.path(), "a2", list, lp, "m", Repeat({7}, 5));
  EXPECT_THROW(LoadInputs({a, a2}, {}), UsageError);
  // Through the program: exit 1 with one line, exit 2 for a missing file.
  const auto cli = RunGrop({"report", "--results", g.string(), "--out", (dir / "o").string()});
  EXPECT_EQ(cli.exit_code, 1);
  EXPECT_EQ(std::count(cli.err.begin(), cli.err.end(), '\n'), 1) << cli.err;
  EXPECT_NE(cli.err.find("grop: error: "), std::string::npos);
  const auto missing =
      RunGrop({"report", "--results", (dir / "nope.csv").string(), "--out", (dir / "o").string()});
  EXPECT_EQ(missing.exit_code, 2) << missing.err;
}

TEST(Report, ResultsWithoutProvenanceNeedOneMatchingList) {
  TempDir dir;
  const PairList list = Named(MakeSyntheticPairList(5, {"a"}, 31), "solo");
  const fs::path lp = WriteList(dir.path(), list);
  const auto a = WriteRun(dir.path(), "foreign", list, lp, "m", Repeat({5}, 5));
  fs::remove(ProvenancePath(a));
  EXPECT_THROW(LoadInputs({a}, {}), FormatError);
  const Inputs in = LoadInputs({a}, {lp});
  ASSERT_EQ(in.runs.size(), 1u);
  EXPECT_EQ(in.runs[0].method, "foreign");
  EXPECT_EQ(in.warnings.size(), 1u);
}

// Every file of two reports made from the same inputs, byte for byte.
TEST(Report, RerunsWriteIdenticalFiles) {
  TempDir dir;
  const PairList list =
      Named(MakeSyntheticPairList(24, {"a", "b"}, 32, Averaging::kPerObject), "det");
  const fs::path lp = WriteList(dir.path(), list);
  const auto a = WriteRun(dir.path(), "a", list, lp, "m1", Repeat({5, 20, 40}, 24));
  const auto b = WriteRun(dir.path(), "b", list, lp, "m2", Repeat({25, 10}, 24));
  ReportOptions o = Fast(100);
  o.plots = true;
  const fs::path out1 = dir / "out1", out2 = dir / "out2";
  const auto w1 = WriteReport(BuildReport(LoadInputs({a, b}, {}), o), out1);
  const auto w2 = WriteReport(BuildReport(LoadInputs({a, b}, {}), o), out2);
  WriteReport(BuildReport(LoadInputs({b, a}, {}), o), out2);  // order of inputs does not matter
  ASSERT_EQ(w1, w2);
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(out1)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), out1);
    EXPECT_EQ(ReadFile(e.path()), ReadFile(out2 / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, static_cast<int>(w1.size()));  // no stray temporary files
  EXPECT_TRUE(fs::exists(out1 / "plots" / "angle-det.svg"));
  EXPECT_TRUE(fs::exists(out1 / "plots" / "angle-det.png"));
}

std::string Chromium() {
  for (const char* c : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (fs::exists(c)) return c;
  return "";
}

int Shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The page in a real browser: it loads, shows every table and every plot, and a screenshot is made
// (set GROP_REPORT_SCREENSHOT=path to keep it, and the report beside it as path.report/).
TEST(ReportHtml, HeadlessChromiumShowsEveryTableAndPlot) {
  const std::string chromium = Chromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (apt-get install chromium)";
  TempDir dir;
  const PairList list =
      Named(MakeSyntheticPairList(60, {"cat", "duck"}, 33, Averaging::kPerObject), "lm-test");
  const fs::path lp = WriteList(dir.path(), list);
  std::vector<fs::path> results = {
      WriteRun(dir.path(), "ours", list, lp, "ours", Repeat({4, 12, 22, 35, 80}, 60),
               {{"hypotheses", 5000}}),
      WriteRun(dir.path(), "relpose", list, lp, "relpose", Repeat({8, 25, 33, 60, 120}, 60)),
  };
  // Two jitter variants of a pooled list.
  const PairList base = MakeSyntheticPairList(40, {"x"}, 34);
  for (int v = 0; v < 2; ++v) {
    PairList l = base;
    l.name = "obj-jitter-" + std::to_string(v);
    l.protocol["jitter"] = 0.1 * v;
    for (Pair& p : l.pairs) p.reference.bbox.w += v;
    l.sha256 = CanonicalPairsSha256(PairsToJson(l.pairs));
    const fs::path p = WriteList(dir.path(), l);
    results.push_back(WriteRun(dir.path(), "ours-j" + std::to_string(v), l, p, "ours",
                               Repeat({5, 20, v ? 40.0 : 25.0}, 40), {{"hypotheses", 5000}}));
  }
  const fs::path out = dir / "report";
  std::vector<std::string> args = {"report",      "--out", out.string(),
                                   "--bootstrap", "200",   "--results"};
  for (const auto& r : results) args.push_back(r.string());
  const auto run = RunGrop(args);
  ASSERT_EQ(run.exit_code, 0) << run.err;

  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-background-networking "
      "--disable-component-update --disable-sync --no-first-run --virtual-time-budget=5000 ";
  const std::string url = "file://" + (out / "index.html").string();
  const fs::path dom = dir / "dom.html", shot = dir / "shot.png";
  ASSERT_EQ(
      Shell(chromium + flags + "--user-data-dir=" + (dir / "profile1").string() + " --dump-dom '" +
            url + "' > '" + dom.string() + "' 2> '" + (dir / "err1").string() + "'"),
      0)
      << ReadFile(dir / "err1");
  const std::string d = ReadFile(dom);
  for (const char* id :
       {"leaderboard-lm-test", "significance-lm-test", "leaderboard-obj-jitter-0", "provenance",
        "jitter", "fig-angle-lm-test", "fig-cdf-lm-test", "fig-jitter-obj-jitter-0"})
    EXPECT_NE(d.find(std::string("id=\"") + id + "\""), std::string::npos) << id;
  const std::regex table_re("<table");
  const long tables =
      std::distance(std::sregex_iterator(d.begin(), d.end(), table_re), std::sregex_iterator());
  // lm-test: leaderboard, paired tests, 3 per-object; each jitter list: leaderboard;
  // the jitter table; provenance.
  EXPECT_EQ(tables, 5 + 2 + 1 + 1);
  // 2 plots per list (3 lists) and 1 jitter plot, every one decoded.
  EXPECT_NE(d.find("data-images-total=\"7\""), std::string::npos);
  EXPECT_NE(d.find("data-images-loaded=\"7\""), std::string::npos);
  EXPECT_NE(d.find("7 of 7 plots shown"), std::string::npos);
  EXPECT_EQ(d.find("http://"), std::string::npos);
  EXPECT_EQ(d.find("https://"), std::string::npos);

  ASSERT_EQ(Shell(chromium + flags + "--user-data-dir=" + (dir / "profile2").string() +
                  " --window-size=1280,4000 --screenshot='" + shot.string() + "' '" + url +
                  "' > /dev/null 2> '" + (dir / "err2").string() + "'"),
            0)
      << ReadFile(dir / "err2");
  ASSERT_TRUE(fs::exists(shot));
  EXPECT_GT(fs::file_size(shot), 10000u);
  if (const char* keep = std::getenv("GROP_REPORT_SCREENSHOT")) {  // to look at by hand
    fs::copy_file(shot, keep, fs::copy_options::overwrite_existing);
    fs::copy(out, std::string(keep) + ".report",
             fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  }
}

// A published leaderboard (reports/leaderboard/NAME.*) is what its published per-pair results
// (reports/leaderboard/NAME/) give through `grop report`, byte for byte, as
// scripts/full_leaderboard.sh makes it (LIST=pairs/lists/NAME.json). Skipped while a method's run
// is not complete (the full list takes sessions; the script resumes it). The script runs from
// the repository root with relative results paths, which leaderboard.csv's `results` column
// records as given, so the report here is made the same way, from the root. No `--pairs`: each
// provenance names its list relative to itself (RecordedPath), which reads on every clone.
void ExpectPublishedLeaderboardFromItsResults(const std::string& name) {
  const fs::path root = GROP_SOURCE_DIR;
  const fs::path dir = "reports/leaderboard/" + name;  // relative to root, as the script
  struct InFolder {  // the working directory for this test only (SpawnGrop's child inherits it)
    fs::path before = fs::current_path();
    explicit InFolder(const fs::path& p) { fs::current_path(p); }
    ~InFolder() { fs::current_path(before); }
  } in_root(root);
  // The methods, in the order the script reports them: its `all=(...)` line, so that the two
  // cannot drift apart.
  std::vector<std::string> methods;
  {
    const std::string script = ReadFile(root / "scripts/full_leaderboard.sh");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(script, m, std::regex(R"(\nall=\(([^)]*)\))")))
        << "scripts/full_leaderboard.sh has no all=(...) line";
    std::istringstream names(m[1].str());
    for (std::string n; names >> n;) methods.push_back(n);
    ASSERT_GE(methods.size(), 9u);
  }
  std::vector<std::string> args = {"report", "--no-plots", "--results"};
  for (const std::string& m : methods) {
    const fs::path prov = dir / (m + ".json");
    if (!fs::exists(prov) || Json::parse(ReadFile(prov)).value("status", "") != "complete")
      GTEST_SKIP() << prov << " is not complete yet (scripts/full_leaderboard.sh resumes it)";
    args.push_back((dir / (m + ".csv")).string());
  }
  TempDir tmp;
  args.insert(args.end(), {"--out", tmp.path().string()});
  const auto r = RunGrop(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"leaderboard.csv", "leaderboard.md", "significance.csv"})
    EXPECT_EQ(ReadFile(tmp / f), ReadFile(root / "reports/leaderboard" / (name + "." + f)))
        << name << "." << f
        << " differs from what the published results give; rerun scripts/full_leaderboard.sh";
}

// Published files name no machine's folders (issue 47): no string value of a JSON file and no
// word of a text file in reports/leaderboard/, methods/weights/ or pairs/lists/ is an absolute
// path, so a published leaderboard reads the same on every clone. grop records the paths inside
// the repository relative to the results file (grop/results.h, RecordedPath);
// scripts/relative_provenance.py rewrote the files made before that rule.
TEST(PublishedFiles, HoldNoAbsolutePath) {
  const fs::path root = GROP_SOURCE_DIR;
  // "/name/" after the start of the text, a space, a quote, '(', '=', ',' or ':' (a hand scan:
  // std::regex recurses per character on these multi-megabyte CSVs).
  auto absolute_path_in = [](const std::string& t) -> std::string {
    const auto name_char = [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
    };
    for (size_t i = 0; i < t.size(); ++i) {
      if (t[i] != '/' || (i > 0 && !std::strchr(" \t\n\"'(=,:", t[i - 1]))) continue;
      size_t j = i + 1;
      while (j < t.size() && name_char(t[j])) ++j;
      if (j > i + 1 && j < t.size() && t[j] == '/') return t.substr(i, 60);
    }
    return "";
  };
  int files = 0;
  std::function<void(const Json&, const std::string&, const fs::path&)> walk =
      [&](const Json& j, const std::string& where, const fs::path& file) {
        if (j.is_string()) {
          const std::string v = j.get<std::string>();
          EXPECT_FALSE(!v.empty() && v[0] == '/') << file << ": " << where << " is " << v;
        } else if (j.is_structured()) {
          for (auto it = j.begin(); it != j.end(); ++it)
            walk(*it, where + "/" + (j.is_object() ? it.key() : "[]"), file);
        }
      };
  for (const char* folder : {"reports/leaderboard", "methods/weights", "pairs/lists"}) {
    for (const auto& e : fs::recursive_directory_iterator(root / folder)) {
      if (!e.is_regular_file()) continue;
      const std::string ext = e.path().extension().string();
      if (ext != ".json" && ext != ".csv" && ext != ".md" && ext != ".log" && ext != ".txt" &&
          ext != ".tex")
        continue;  // weights.pt, plots: binary
      ++files;
      const std::string text = ReadFile(e.path());
      if (ext == ".json") {
        walk(Json::parse(text), "", e.path());
      } else {
        const std::string found = absolute_path_in(text);
        EXPECT_EQ(found, "") << e.path() << " names an absolute path";
      }
    }
  }
  EXPECT_GT(files, 50);
}

TEST(PublishedLeaderboard, TheFullListsTablesAreWhatItsPublishedResultsGive) {
  ExpectPublishedLeaderboardFromItsResults("grop-synth-test");
}

// The in-plane sanity list's (the issue's 90% Acc@15 target for the learned methods is read off
// it; this test checks only that the tables are the results').
TEST(PublishedLeaderboard, TheInPlaneSanityListsTablesAreWhatItsPublishedResultsGive) {
  ExpectPublishedLeaderboardFromItsResults("grop-synth-inplane-mini");
}

// The real LM-O list's, per-object averaging included.
TEST(PublishedLeaderboard, TheLmoListsTablesAreWhatItsPublishedResultsGive) {
  ExpectPublishedLeaderboardFromItsResults("lmo-mini");
}

TEST(Text, Escaping) {
  EXPECT_EQ(LatexEscape("a_b & 50% #1 {x} ~^\\"),
            "a\\_b \\& 50\\% \\#1 \\{x\\} \\textasciitilde{}\\textasciicircum{}\\textbackslash{}");
  EXPECT_EQ(HtmlEscape("<a href=\"x\">&'"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(Base64("Man"), "TWFu");
  EXPECT_EQ(Base64("Ma"), "TWE=");
  EXPECT_EQ(Base64("M"), "TQ==");
  EXPECT_EQ(Fixed(-0.0001, 1), "0.0");
  EXPECT_EQ(Fixed(NAN, 1, "-"), "-");
  EXPECT_EQ(FormatP(0.031249), "p=0.0312");
}

}  // namespace
}  // namespace grop::reports
