// End-to-end tests of the `grop` program: exit codes, one-line errors, eval and pairs commands.
#include <gtest/gtest.h>

#include "grop/files.h"
#include "grop/pair_list.h"
#include "grop/results.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::MakeSyntheticPairList;
using testing::RunGrop;
using testing::TempDir;
using testing::WriteText;

int Lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

TEST(Cli, VersionNamesTheGitRevision) {
  const auto r = RunGrop({"--version"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("grop 0."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("git "), std::string::npos) << r.out;
}

TEST(Cli, HelpWorksOnEveryLevel) {
  for (const auto& args : std::vector<std::vector<std::string>>{{"--help"},
                                                                {"eval", "--help"},
                                                                {"pairs", "--help"},
                                                                {"pairs", "info", "--help"},
                                                                {"pairs", "seal", "--help"}}) {
    const auto r = RunGrop(args);
    EXPECT_EQ(r.exit_code, 0) << args[0];
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << r.out;
  }
}

TEST(Cli, UsageErrorsExitTwoWithOneLine) {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {},
           {"frobnicate"},
           {"eval", "--bogus"},
           {"eval", "--pairs", "/no/such/file.json", "--results", "/no/such.csv"},
           {"pairs"},
           {"pairs", "info"}}) {
    const auto r = RunGrop(args);
    EXPECT_EQ(r.exit_code, 2) << (args.empty() ? "" : args[0]) << ": " << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_EQ(r.err.rfind("grop: error: ", 0), 0u) << r.err;
  }
}

class CliWithFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    list = MakeSyntheticPairList(6, {"cat", "duck"}, 11, Averaging::kPerObject);
    WritePairList(tmp / "pairs.json", list);
    ResultsAppender app(tmp / "r.csv");
    for (const auto& p : list.pairs) {
      ResultRow row;
      row.pair_id = p.id;
      row.R = p.R_gt * RotZ(RadFromDeg(p.object == "cat" ? 10 : 40));
      row.time_s = 0.5;
      app.Append(row);
    }
  }
  void WriteProvenance(const std::string& sha) {
    WriteText(tmp / "r.json", Json({{"pairs", {{"name", list.name}, {"sha256", sha}}}}).dump());
  }
  TempDir tmp;
  PairList list;
};

TEST_F(CliWithFiles, EvalPrintsTheProtocolFiguresAsJson) {
  WriteProvenance(list.sha256);
  const auto r = RunGrop({"eval", "--pairs", (tmp / "pairs.json").string(), "--results",
                          (tmp / "r.csv").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["n"], 6);
  EXPECT_EQ(j["failures"], 0);
  EXPECT_NEAR(j["mean_err_deg"].get<double>(), 25.0, 1e-6);  // (10 + 40) / 2, per object
  EXPECT_NEAR(j["acc30_pct"].get<double>(), 50.0, 1e-9);
  EXPECT_EQ(j["averaging"], "per-object");
  EXPECT_EQ(j["pairs_sha256"], list.sha256);
  EXPECT_NEAR(j["per_object"]["duck"]["mean_err_deg"].get<double>(), 40.0, 1e-6);
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST_F(CliWithFiles, EvalTablePrintsFailuresAlways) {
  WriteProvenance(list.sha256);
  const auto r = RunGrop(
      {"eval", "--pairs", (tmp / "pairs.json").string(), "--results", (tmp / "r.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("failures: 0 of 6"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cat"), std::string::npos);
}

// A partial results file (a run still going, one shard): by default each missing pair is a
// failure scored as the identity (PROTOCOL.md); --present-only scores only the pairs with a row
// and says so in a warning.
TEST_F(CliWithFiles, EvalPresentOnlyScoresOnlyThePairsWithARowAndSaysSo) {
  WriteProvenance(list.sha256);
  int cats = 0;
  {
    ResultsAppender app(tmp / "cat.csv");
    for (const auto& p : list.pairs) {
      if (p.object != "cat") continue;
      ResultRow row;
      row.pair_id = p.id;
      row.R = p.R_gt * RotZ(RadFromDeg(10));
      app.Append(row);
      ++cats;
    }
  }
  std::filesystem::copy_file(tmp / "r.json", tmp / "cat.json");
  ASSERT_GT(cats, 0);
  ASSERT_LT(cats, static_cast<int>(list.pairs.size()));
  const std::vector<std::string> base = {
      "eval",  "--pairs", (tmp / "pairs.json").string(), "--results", (tmp / "cat.csv").string(),
      "--json"};
  const auto all = RunGrop(base);
  ASSERT_EQ(all.exit_code, 0) << all.err;
  const Json ja = Json::parse(all.out);
  EXPECT_EQ(ja["n"], static_cast<int>(list.pairs.size()));
  EXPECT_EQ(ja["failures"], static_cast<int>(list.pairs.size()) - cats);
  std::vector<std::string> args = base;
  args.push_back("--present-only");
  const auto some = RunGrop(args);
  ASSERT_EQ(some.exit_code, 0) << some.err;
  const Json js = Json::parse(some.out);
  EXPECT_EQ(js["n"], cats);
  EXPECT_EQ(js["failures"], 0);
  EXPECT_NEAR(js["mean_err_deg"].get<double>(), 10.0, 1e-6);
  EXPECT_NEAR(js["acc15_pct"].get<double>(), 100.0, 1e-9);
  EXPECT_FALSE(js["per_object"].contains("duck"));
  EXPECT_NE(some.err.find("--present-only: scored the " + std::to_string(cats) + " of " +
                          std::to_string(list.pairs.size())),
            std::string::npos)
      << some.err;
}

TEST_F(CliWithFiles, EvalWarnsWithoutProvenanceAndRefusesAnotherList) {
  auto r = RunGrop({"eval", "--pairs", (tmp / "pairs.json").string(), "--results",
                    (tmp / "r.csv").string(), "--json"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no provenance"), std::string::npos) << r.err;
  WriteProvenance("0123abcd");
  r = RunGrop(
      {"eval", "--pairs", (tmp / "pairs.json").string(), "--results", (tmp / "r.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("0123abcd"), std::string::npos);
  EXPECT_NE(r.err.find(list.sha256), std::string::npos);
}

TEST_F(CliWithFiles, MalformedFilesFailWithExitOneNamingTheFile) {
  WriteText(tmp / "broken.json", "{\"format\": \"grop-pairs\", ");
  const auto r = RunGrop({"pairs", "info", (tmp / "broken.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("broken.json"), std::string::npos) << r.err;
}

TEST_F(CliWithFiles, PairsInfoReportsCountsHistogramAndHash) {
  const auto r = RunGrop({"pairs", "info", (tmp / "pairs.json").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["count"], 6);
  EXPECT_EQ(j["sha256"], list.sha256);
  EXPECT_EQ(j["pairs_per_object"]["cat"], 3);
  int total = 0;
  for (const auto& b : j["angle_histogram"]) total += b["count"].get<int>();
  EXPECT_EQ(total, 6);
  EXPECT_EQ(j["angle_histogram"].size(), 18u);
  // The per-object medians (grop/pair_stats.h): this list records no visible fraction.
  EXPECT_EQ(j["per_object"]["cat"]["pairs"], 3);
  EXPECT_TRUE(j["per_object"]["cat"]["median_visible_fraction"].is_null());
  EXPECT_GT(j["all"]["median_box_px"].get<double>(), 0);
  const auto text = RunGrop({"pairs", "info", (tmp / "pairs.json").string()});
  EXPECT_NE(text.out.find(list.sha256), std::string::npos);
  EXPECT_NE(text.out.find("(all)"), std::string::npos) << text.out;
}

TEST_F(CliWithFiles, PairsSealFillsCountAndHashOfAForeignList) {
  PairList copy = list;
  Json foreign = Json::parse(SerializePairList(copy));
  foreign.erase("sha256");
  foreign["count"] = 1;  // stale
  WriteText(tmp / "foreign.json", foreign.dump(2));
  EXPECT_EQ(RunGrop({"pairs", "info", (tmp / "foreign.json").string()}).exit_code, 1);
  const auto r =
      RunGrop({"pairs", "seal", (tmp / "foreign.json").string(), (tmp / "sealed.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(list.sha256), std::string::npos);
  const PairList sealed = ReadPairList(tmp / "sealed.json");
  EXPECT_EQ(sealed.sha256, list.sha256);
  EXPECT_EQ(sealed.pairs.size(), 6u);
}

}  // namespace
}  // namespace grop

namespace grop {
namespace {

TEST(Cli, AListWrittenInPythonHashesAsGropHashesIt) {
  // examples/foreign_list.py computes the canonical hash with Python's json module alone.
  if (std::system("python3 --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no python3";
  TempDir tmp;
  const std::string script = std::string(GROP_SOURCE_DIR "/examples/foreign_list.py");
  ASSERT_EQ(std::system(("python3 " + script + " " + tmp.path().string() + " --pairs 300").c_str()),
            0);
  const auto r = RunGrop(
      {"pairs", "seal", (tmp / "foreign-pairs.json").string(), (tmp / "sealed.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string py = ReadFile(tmp / "foreign-pairs.sha256");
  py.erase(py.find_last_not_of("\n") + 1);
  EXPECT_EQ(ReadPairList(tmp / "sealed.json").sha256, py);
  const auto ev = RunGrop({"eval", "--pairs", (tmp / "sealed.json").string(), "--results",
                           (tmp / "foreign-results.csv").string(), "--json"});
  ASSERT_EQ(ev.exit_code, 0) << ev.err;
  EXPECT_EQ(Json::parse(ev.out)["n"], 300);
}

}  // namespace
}  // namespace grop

namespace grop {
namespace {

TEST(CliMakePairs, BadRootsAndImpossibleRequestsAreOneLineErrors) {
  TempDir tmp;
  auto r = RunGrop({"make-pairs", "--protocol", "linemod", "--root", tmp.path().string(), "--out",
                    (tmp / "l.json").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(tmp.path().string()), std::string::npos) << r.err;
  r = RunGrop({"make-pairs", "--protocol", "nope", "--root", ".", "--out", "x.json"});
  EXPECT_EQ(r.exit_code, 2);
  const auto data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  r = RunGrop({"make-pairs", "--protocol", "lmo", "--root", (data / "lmo-mini").string(), "--out",
               (tmp / "l.json").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("candidate pairs"), std::string::npos) << r.err;
  r = RunGrop({"make-pairs", "--protocol", "lmo", "--root", (data / "lmo-mini").string(), "--out",
               (tmp / "l.json").string(), "--objects", "cat,toaster", "--pairs-per-object", "5"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("toaster"), std::string::npos) << r.err;
}

TEST(CliMakePairs, JitterLevelsWriteOneByteStableListPerLevel) {
  const auto data = testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  TempDir tmp;
  const std::vector<std::string> args = {"make-pairs",
                                         "--protocol",
                                         "lmo",
                                         "--root",
                                         (data / "lmo-mini").string(),
                                         "--pairs-per-object",
                                         "20",
                                         "--jitter-levels",
                                         "0,0.1,0.3",
                                         "--out"};
  auto a = args, b = args;
  a.push_back((tmp / "a" / "lmo.json").string());
  b.push_back((tmp / "b" / "lmo.json").string());
  ASSERT_EQ(RunGrop(a).exit_code, 0);
  ASSERT_EQ(RunGrop(b).exit_code, 0);
  const PairList l0 = ReadPairList(tmp / "a" / "lmo.jitter-0.00.json");
  const PairList l3 = ReadPairList(tmp / "a" / "lmo.jitter-0.30.json");
  EXPECT_EQ(l0.pairs.size(), 60u);
  for (size_t i = 0; i < l0.pairs.size(); ++i) EXPECT_EQ(l0.pairs[i].id, l3.pairs[i].id);
  for (const char* f : {"lmo.jitter-0.00.json", "lmo.jitter-0.10.json", "lmo.jitter-0.30.json"})
    EXPECT_EQ(ReadFile(tmp / "a" / f), ReadFile(tmp / "b" / f)) << f;
  // The stored root is relative to the list, so the list finds its images.
  EXPECT_TRUE(std::filesystem::exists(tmp / "a" / l0.dataset["root"].get<std::string>() /
                                      l0.pairs[0].query.image));
}

}  // namespace
}  // namespace grop

namespace grop {
namespace {

TEST(CliMakePairs, SynthRendersOnceReusesTheCacheAndIsByteStable) {
  TempDir tmp;
  const std::vector<std::string> base = {
      "make-pairs", "--protocol", "synth",   "--synth-objects",        "3",    "--views", "4",
      "--size",     "64",         "--cache", (tmp / "cache").string(), "--out"};
  auto a = base, b = base;
  a.push_back((tmp / "a.json").string());
  b.push_back((tmp / "b.json").string());
  b.insert(b.end(), {"--threads", "1"});
  auto r = RunGrop(a);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("rendering GROP-Synth"), std::string::npos) << r.err;
  r = RunGrop(b);  // same parameters: the renders are reused, the list is the same bytes
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("rendering GROP-Synth"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile(tmp / "a.json"), ReadFile(tmp / "b.json"));
  const PairList l = ReadPairList(tmp / "a.json");
  EXPECT_EQ(l.Objects().size(), 3u);
  EXPECT_EQ(l.averaging, Averaging::kPooled);
  EXPECT_EQ(l.protocol["name"], "synth");
  // Changed parameters render again.
  auto c = base;
  c[8] = "48";
  c.push_back((tmp / "c.json").string());
  r = RunGrop(c);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("parameters changed"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace grop

namespace grop {
namespace {

TEST(CliSweep, RunsMissingJobsThroughTheRunnerThenSkipsThem) {
  TempDir tmp;
  ASSERT_EQ(RunGrop({"make-pairs", "--protocol", "synth", "--synth-objects", "2", "--views", "3",
                     "--size", "48", "--cache", (tmp / "cache").string(), "--out",
                     (tmp / "list.json").string()})
                .exit_code,
            0);
  const Json spec = {
      {"format", "grop-sweep"},
      {"version", 1},
      {"name", "tiny"},
      {"out", (tmp / "sweep").string()},
      {"methods", {{{"name", "identity"}}, {{"name", "random"}, {"options", {{"seed", 3}}}}}},
      {"pairs", {(tmp / "list.json").string()}},
      {"run", {{"threads", 1}}},
      {"report", {{"seed", 1}, {"bootstrap", 50}}}};
  WriteText(tmp / "spec.json", spec.dump());
  auto r = RunGrop({"sweep", (tmp / "spec.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0 jobs already done, 2 run"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(tmp / "sweep" / "report" / "leaderboard.csv"));
  r = RunGrop({"sweep", (tmp / "spec.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 jobs already done, 0 run"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace grop
