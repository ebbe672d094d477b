// Tests of the sweep spec, plan and loop, with a stand-in for `grop run`.
#include <gtest/gtest.h>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/results.h"
#include "reports/sweep.h"
#include "test_util.h"

namespace grop::reports {
namespace {

namespace fs = std::filesystem;
using testing::MakeSyntheticPairList;
using testing::TempDir;

SweepSpec Shipped(const std::string& name) {
  return ReadSweepSpec(fs::path(GROP_SOURCE_DIR) / "sweeps" / (name + ".json"));
}

TEST(SweepSpec, ShippedSpecsParse) {
  const SweepSpec jitter = Shipped("jitter");
  EXPECT_EQ(jitter.methods.size(), 5u);
  ASSERT_EQ(jitter.pairs.size(), 7u);
  EXPECT_EQ(jitter.pairs[0], "pairs/lists/grop-synth-test.json");
  EXPECT_EQ(jitter.pairs[6], "pairs/lists/grop-synth-test.jitter-0.30.json");
  const SweepSpec ablation = Shipped("ablation");
  ASSERT_EQ(ablation.methods.size(), 6u);
  EXPECT_EQ(ablation.methods[1].variant, "w/o attention");
  EXPECT_EQ(ablation.methods[1].options, Json({{"attention", false}}));
  EXPECT_EQ(ablation.methods[5].options, Json({{"head", "energy"}}));
  // The same variants on the family the weights are trained on, runnable without LINEMOD.
  const SweepSpec synth = Shipped("ablation-synth");
  ASSERT_EQ(synth.methods.size(), ablation.methods.size());
  for (size_t i = 0; i < synth.methods.size(); ++i)
    EXPECT_EQ(synth.methods[i].options, ablation.methods[i].options) << i;
  ASSERT_EQ(synth.pairs.size(), 1u);
  EXPECT_EQ(synth.pairs[0], "pairs/lists/grop-synth-mini.json");
  const SweepSpec hyp = Shipped("hypotheses");
  ASSERT_EQ(hyp.methods.size(), 6u);
  EXPECT_EQ(hyp.methods.front().options["hypotheses"], 1000);
  EXPECT_EQ(hyp.methods.back().options["hypotheses"], 50000);
}

TEST(SweepSpec, VariantsTimesGridOverBaseOptions) {
  const SweepSpec s = ParseSweepSpec(R"({"format": "grop-sweep", "version": 1, "name": "t",
    "out": "o", "pairs": ["a.json"],
    "methods": [{"name": "m", "options": {"x": 1, "y": 1},
                 "variants": [{"label": "v1", "options": {"x": 2}}, {"options": {"z": true}}],
                 "grid": {"h": [10, 20]}}]})",
                                     "t.json");
  ASSERT_EQ(s.methods.size(), 4u);
  EXPECT_EQ(s.methods[0].options, Json({{"x", 2}, {"y", 1}, {"h", 10}}));
  EXPECT_EQ(s.methods[0].variant, "v1, h=10");
  EXPECT_EQ(s.methods[3].options, Json({{"x", 1}, {"y", 1}, {"z", true}, {"h", 20}}));
  EXPECT_EQ(s.methods[3].variant, " (z=true), h=20");
}

TEST(SweepSpec, BadSpecsNameTheField) {
  auto err = [](const std::string& text) {
    try {
      ParseSweepSpec(text, "s.json");
    } catch (const FormatError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head = R"({"format": "grop-sweep", "version": 1, "name": "t", "out": "o", )";
  EXPECT_NE(err(head + R"("pairs": ["a"], "methods": [{"name": "m", "opts": {}}]})")
                .find("methods[0].opts: unknown field"),
            std::string::npos);
  EXPECT_NE(
      err(head + R"("pairs": [{"template": "a.json", "jitter": [0]}], "methods": [{"name": "m"}]})")
          .find("pairs[0].template"),
      std::string::npos);
  EXPECT_NE(err(head + R"("pairs": [], "methods": [{"name": "m"}]})").find("pairs: no pair lists"),
            std::string::npos);
  EXPECT_NE(err(R"({"format": "other", "version": 1})").find("format"), std::string::npos);
}

// A stand-in for `grop run`: perfect predictions, provenance as the runner writes it (options as
// given by --set, i.e. strings, plus a default the spec does not name).
void FakeRun(const SweepJob& job, const Json&, int* calls) {
  ++*calls;
  const PairList list = ReadPairList(job.pairs);
  ResultsAppender out(job.results);
  for (const Pair& p : list.pairs) {
    ResultRow row;
    row.pair_id = p.id;
    row.R = p.R_gt;
    row.time_s = 0.01;
    out.Append(row);
  }
  Json opts = {{"default_only", 3}};
  for (const auto& [k, v] : job.method.options.items())
    opts[k] = v.is_string() ? v : Json(v.dump());
  const Json prov = {
      {"method", {{"name", job.method.name}, {"options", opts}}},
      {"pairs", {{"name", list.name}, {"sha256", list.sha256}, {"path", job.pairs}}}};
  WriteFileAtomic(ProvenancePath(job.results), prov.dump(2));
}

TEST(Sweep, RunsWhatIsMissingSkipsWhatIsDoneAndReports) {
  TempDir dir;
  std::vector<std::string> lists;
  for (const char* name : {"l1", "l2"}) {
    PairList l = MakeSyntheticPairList(6, {"a"}, name[1]);
    l.name = name;
    const fs::path p = dir / (std::string(name) + ".json");
    WritePairList(p, l);
    lists.push_back(p.string());
  }
  const Json spec_json = {{"format", "grop-sweep"},
                          {"version", 1},
                          {"name", "t"},
                          {"out", (dir / "out").string()},
                          {"pairs", lists},
                          {"methods", {{{"name", "m"}, {"grid", {{"hypotheses", {100, 200}}}}}}},
                          {"report", {{"bootstrap", 50}}}};
  SweepSpec spec = ParseSweepSpec(spec_json.dump(), "t.json");
  spec.report.plots = false;
  int calls = 0;
  const RunOneFn run = [&](const SweepJob& j, const Json& r) { FakeRun(j, r, &calls); };

  EXPECT_THROW(RunSweep(spec, nullptr), IoError);  // no runner, jobs missing: nothing touched
  EXPECT_FALSE(fs::exists(dir / "out"));
  SweepSummary s = RunSweep(spec, run);
  EXPECT_EQ(calls, 4);
  EXPECT_EQ(s.ran, 4);
  const std::string csv = ReadFile(dir / "out" / "report" / "leaderboard.csv");
  EXPECT_NE(csv.find("\"\"hypotheses\"\":\"\"100\"\""), std::string::npos) << csv;
  EXPECT_NE(ReadFile(dir / "out" / "report" / "leaderboard.md").find("| m (hypotheses=200) |"),
            std::string::npos);

  s = RunSweep(spec, run);  // everything done: nothing runs
  EXPECT_EQ(calls, 4);
  EXPECT_EQ(s.done_before, 4);
  RunSweep(spec, nullptr);  // and no runner is needed

  // A partial file is resumed; a file made on another list is stale and moved aside.
  auto jobs = PlanSweep(spec);
  const fs::path partial = jobs[0].results, stale = jobs[3].results;
  std::string text = ReadFile(partial);
  text.erase(text.rfind('\n', text.size() - 2) + 1);
  WriteFileAtomic(partial, text);
  Json prov = Json::parse(ReadFile(ProvenancePath(stale)));
  prov["pairs"]["sha256"] = std::string(64, '0');
  WriteFileAtomic(ProvenancePath(stale), prov.dump());
  jobs = PlanSweep(spec);
  EXPECT_EQ(jobs[0].state, JobState::kPartial);
  EXPECT_EQ(jobs[0].why, "5 of 6 pairs");
  EXPECT_EQ(jobs[3].state, JobState::kStale);
  EXPECT_NE(jobs[3].why.find("made on pair list sha256 000000000000"), std::string::npos);
  EXPECT_EQ(jobs[1].state, JobState::kDone);
  fs::remove(partial);  // the stand-in does not resume: start it again
  RunSweep(spec, run);
  EXPECT_EQ(calls, 6);
  EXPECT_TRUE(fs::exists(stale.string() + ".stale"));
}

// A sweep of one method `m` (its spec entry: `method`) on one 4-pair list written into `dir`,
// reporting without plots.
SweepSpec OneListSweep(const TempDir& dir, const Json& method) {
  PairList l = MakeSyntheticPairList(4, {"a"}, 1);
  l.name = "l";
  WritePairList(dir / "l.json", l);
  const Json spec_json = {{"format", "grop-sweep"},
                          {"version", 1},
                          {"name", "t"},
                          {"out", (dir / "out").string()},
                          {"pairs", {(dir / "l.json").string()}},
                          {"methods", {method}},
                          {"report", {{"bootstrap", 20}}}};
  SweepSpec spec = ParseSweepSpec(spec_json.dump(), "t.json");
  spec.report.plots = false;
  return spec;
}

// The report names each row as the spec names its variant (an ablation table reads "w/o
// attention", not the options that differ).
TEST(Sweep, RowsCarryTheSpecsVariantLabels) {
  TempDir dir;
  const SweepSpec spec =
      OneListSweep(dir, {{"name", "m"},
                         {"variants",
                          {{{"label", "full"}, {"options", Json::object()}},
                           {{"label", "w/o attention"}, {"options", {{"attention", false}}}}}}});
  int calls = 0;
  RunSweep(spec, [&](const SweepJob& j, const Json& r) { FakeRun(j, r, &calls); });
  const std::string md = ReadFile(dir / "out" / "report" / "leaderboard.md");
  EXPECT_NE(md.find("| m (full) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| m (w/o attention) |"), std::string::npos) << md;
}

// The report fills an option that some results lack from the method's default, as `grop report`
// does: here one variant's results were made before the option "s" existed.
TEST(Sweep, TheReportFillsOptionsOlderResultsLack) {
  TempDir dir;
  const SweepSpec spec = OneListSweep(dir, {{"name", "m"},
                                            {"variants",
                                             {{{"label", "old"}, {"options", Json::object()}},
                                              {{"label", "new"}, {"options", {{"s", "x"}}}}}}});
  int calls = 0;
  RunSweep(spec, [&](const SweepJob& j, const Json& r) { FakeRun(j, r, &calls); });
  const OptionDefaultFn defaults = [](const std::string& method,
                                      const std::string& option) -> std::optional<Json> {
    if (method == "m" && option == "s") return Json("by-default");
    return std::nullopt;
  };
  RunSweep(spec, nullptr, defaults);  // every job done: only the report
  const std::string csv = ReadFile(dir / "out" / "report" / "leaderboard.csv");
  EXPECT_NE(csv.find("by-default"), std::string::npos) << csv;
  RunSweep(spec, nullptr);  // without the defaults the older run keeps its options as recorded
  EXPECT_EQ(ReadFile(dir / "out" / "report" / "leaderboard.csv").find("by-default"),
            std::string::npos);
}

// A job that cannot run (here: its weights are missing) does not stop the others; the sweep then
// fails naming it and its reason, without a report. An interruption stops the sweep at once.
TEST(Sweep, AFailedJobDoesNotStopTheOthers) {
  TempDir dir;
  const SweepSpec spec =
      OneListSweep(dir, {{"name", "m"}, {"grid", {{"hypotheses", {100, 200, 300}}}}});
  int calls = 0;
  const RunOneFn run = [&](const SweepJob& j, const Json& r) {
    if (j.method.options.at("hypotheses") == 100) throw UsageError("m: no weights at w.pt");
    FakeRun(j, r, &calls);
  };
  try {
    RunSweep(spec, run);
    ADD_FAILURE() << "no error";
  } catch (const UsageError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("1 of 3 jobs could not run"), std::string::npos) << what;
    EXPECT_NE(what.find("hypotheses=100"), std::string::npos) << what;
    EXPECT_NE(what.find("m: no weights at w.pt"), std::string::npos) << what;
  }
  EXPECT_EQ(calls, 2);  // the jobs after the failed one ran
  EXPECT_FALSE(fs::exists(dir / "out" / "report" / "leaderboard.csv"));

  int interrupted = 0;
  const RunOneFn stop = [&](const SweepJob&, const Json&) {
    ++interrupted;
    throw SweepInterrupted("sweep interrupted");
  };
  EXPECT_THROW(RunSweep(spec, stop), SweepInterrupted);
  EXPECT_EQ(interrupted, 1);
}

}  // namespace
}  // namespace grop::reports
