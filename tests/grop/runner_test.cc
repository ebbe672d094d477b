// The registry, the built-in trivial methods and the runner, as a library.
#include "grop/runner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "app/builtin_methods.h"
#include "grop/error.h"
#include "grop/files.h"
#include "grop/merge.h"
#include "grop/progress.h"
#include "grop/results.h"
#include "grop/sha256.h"
#include "grop/trivial_methods.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::RowsWithoutTime;
using testing::TempDir;
using testing::WriteRunnablePairList;

// A built-in method with `--set` options, as `grop run` makes it (one registry for every test).
RunMethod Builtin(const std::string& name, const std::vector<std::string>& sets = {}) {
  static const MethodRegistry* reg = [] {
    auto* r = new MethodRegistry;  // never freed: lives as long as the methods made from it
    RegisterBuiltinMethods(*r);
    return r;
  }();
  return RunMethodFromRegistry(*reg, name, reg->MakeOptions(name, sets, nullptr));
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Registry, UnknownMethodListsTheKnownOnes) {
  MethodRegistry r;
  RegisterBuiltinMethods(r);
  const std::string e = ErrorOf([&] { r.Get("nope"); });
  EXPECT_NE(e.find("unknown method 'nope'"), std::string::npos) << e;
  EXPECT_NE(e.find("identity"), std::string::npos) << e;
  EXPECT_NE(e.find("random"), std::string::npos) << e;
  EXPECT_THROW(r.Get("nope"), UsageError);
}

TEST(Registry, OptionsAreCheckedBeforeAnyPairRuns) {
  MethodRegistry r;
  RegisterBuiltinMethods(r);
  EXPECT_THROW(r.MakeOptions("random", {"bogus=1"}, nullptr), UsageError);
  EXPECT_THROW(r.MakeOptions("random", {"seed=abc"}, nullptr), UsageError);
  EXPECT_THROW(r.MakeOptions("random", {"seed=-1"}, nullptr), UsageError);
  const Json file = Json::parse(R"({"seed": 5, "delay_ms": 1})");
  const Options o = r.MakeOptions("random", {"seed=9"}, &file);
  EXPECT_EQ(o.Int("seed"), 9);  // --set after the file
  EXPECT_EQ(o.Int("delay_ms"), 1);
  const Json bad = Json::parse(R"({"seed": "five"})");
  EXPECT_NE(ErrorOf([&] { r.MakeOptions("random", {}, &bad); }).find("expected an integer"),
            std::string::npos);
}

TEST(Registry, RefusesDuplicatesAndInvalidDeclarations) {
  MethodRegistry r;
  RegisterBuiltinMethods(r);
  MethodInfo dup;
  dup.name = "identity";
  auto f = [](const Options&) -> std::unique_ptr<Method> { return nullptr; };
  EXPECT_THROW(r.Register(dup, f), std::invalid_argument);
  MethodInfo bad_default;
  bad_default.name = "x";
  bad_default.options = {OptionSpec::Int("n", 0, "count", 1, 10)};
  EXPECT_THROW(r.Register(bad_default, f), std::invalid_argument);
  MethodInfo bad_crop;
  bad_crop.name = "y";
  bad_crop.crop_size_option = "side";
  EXPECT_THROW(r.Register(bad_crop, f), std::invalid_argument);
}

// Deferred methods (how grop names its LibTorch methods before loading their module): known by
// name without loading; the first lookup that needs one loads the group once; a loader that
// returns other names, or fails, is an error at that lookup, and the next lookup retries.
struct Still : Method {  // R = I
  Prediction Predict(const PairInput&) override { return {}; }
};

TEST(Registry, DeferredMethodsLoadOnceOnFirstUse) {
  MethodRegistry r;
  RegisterTrivialMethods(r);  // identity, random
  int loads = 0;
  bool fail = true;
  auto make = [](const std::string& name) {
    MethodInfo info;
    info.name = name;
    info.options = {OptionSpec::Int("n", 1, "count", 1, 10)};
    return std::pair<MethodInfo, MethodFactory>(
        info, [](const Options&) -> std::unique_ptr<Method> { return std::make_unique<Still>(); });
  };
  r.RegisterDeferred({"late-a", "late-b"}, [&] {
    ++loads;
    if (fail) throw std::runtime_error("module missing");
    return std::vector<std::pair<MethodInfo, MethodFactory>>{make("late-a"), make("late-b")};
  });
  EXPECT_TRUE(r.Has("late-a"));
  const auto names = r.Names();
  EXPECT_NE(std::find(names.begin(), names.end(), "late-b"), names.end());
  EXPECT_NE(ErrorOf([&] { r.Get("nope"); }).find("late-a"), std::string::npos);
  r.Get("identity");
  EXPECT_EQ(loads, 0);  // none of that needed the methods themselves
  EXPECT_EQ(ErrorOf([&] { r.Info("late-b"); }), "module missing");
  fail = false;
  EXPECT_EQ(r.MakeOptions("late-b", {"n=3"}, nullptr).Int("n"), 3);
  EXPECT_EQ(loads, 2);
  EXPECT_NE(r.Create("late-a", r.MakeOptions("late-a", {}, nullptr)), nullptr);
  r.Entries();
  EXPECT_EQ(loads, 2);  // loaded once, then kept
  // Names already taken, and a loader that does not provide what it promised.
  auto f = [](const Options&) -> std::unique_ptr<Method> { return nullptr; };
  EXPECT_THROW(
      r.RegisterDeferred({"identity"},
                         [] { return std::vector<std::pair<MethodInfo, MethodFactory>>{}; }),
      std::invalid_argument);
  MethodRegistry other;
  other.RegisterDeferred({"late-c"}, [&] {
    return std::vector<std::pair<MethodInfo, MethodFactory>>{make("late-d")};
  });
  MethodInfo taken;
  taken.name = "late-c";
  EXPECT_THROW(other.Register(taken, f), std::invalid_argument);
  EXPECT_NE(
      ErrorOf([&] { other.Get("late-c"); }).find("expected late-c, the loader provided late-d"),
      std::string::npos);
}

TEST(Shard, ParsesAndSelectsDeterministically) {
  int i = 0, n = 0;
  ParseShard("1/3", &i, &n);
  EXPECT_EQ(i, 1);
  EXPECT_EQ(n, 3);
  for (const char* bad : {"3/3", "-1/2", "1", "a/b", "1/0", "1/2x"})
    EXPECT_THROW(ParseShard(bad, &i, &n), UsageError) << bad;
  PairList list = testing::MakeSyntheticPairList(10, {"a"}, 1);
  EXPECT_EQ(SelectPairs(list, 1, 3, -1), (std::vector<size_t>{1, 4, 7}));
  EXPECT_EQ(SelectPairs(list, 0, 1, 4), (std::vector<size_t>{0, 1, 2, 3}));
  EXPECT_EQ(SelectPairs(list, 2, 3, 2), (std::vector<size_t>{2, 5}));
}

// A method for isolation tests: behaviour chosen by the pair's index in its id.
class Misbehaving : public Method {
 public:
  Prediction Predict(const PairInput& in) override {
    const int k = std::stoi(in.pair_id.substr(1));
    EXPECT_EQ(in.reference.crop.rows, 64);
    EXPECT_EQ(in.reference.crop.type(), CV_8UC3);
    Prediction p;
    p.score = k;
    switch (k % 6) {
      case 1:
        throw std::runtime_error("boom");
      case 2:
        p.R(0, 0) = std::nan("");
        break;
      case 3:
        p.R(0, 0) = 2;
        break;
      case 4:
        p.status = Status::kError;
        p.message = "no matches";
        break;
      case 5:
        p.status = Status::kFallback;
        p.message = "too few matches";
        break;
    }
    return p;
  }
};

RunMethod MisbehavingMethod() {
  RunMethod m;
  m.info.name = "misbehaving";
  m.info.options = {OptionSpec::Int("crop", 64, "crop side", 8, 512)};
  m.info.crop_size_option = "crop";
  m.options = Options("misbehaving", m.info.options);
  m.create = [] { return std::make_unique<Misbehaving>(); };
  return m;
}

TEST(Runner, EachFailureBecomesAnErrorRowAndTheRunGoesOn) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 12);
  RunOptions o;
  o.out = tmp / "r.csv";
  o.threads = 2;
  const RunSummary s = RunPairs(list, MisbehavingMethod(), o);
  EXPECT_EQ(s.ran, 12u);
  EXPECT_EQ(s.error, 8u);
  EXPECT_EQ(s.fallback, 2u);
  EXPECT_EQ(s.ok, 2u);
  std::map<std::string, ResultRow> rows;
  for (const auto& r : ReadResults(o.out).rows) rows[r.pair_id] = r;
  ASSERT_EQ(rows.size(), 12u);
  EXPECT_EQ(rows["p00001"].status, Status::kError);
  EXPECT_NE(rows["p00001"].message.find("boom"), std::string::npos);
  EXPECT_NE(rows["p00002"].message.find("NaN"), std::string::npos);
  EXPECT_NE(rows["p00003"].message.find("not a rotation"), std::string::npos);
  EXPECT_EQ(rows["p00004"].message, "no matches");
  EXPECT_EQ(rows["p00005"].status, Status::kFallback);
  EXPECT_EQ(rows["p00000"].status, Status::kOk);
  EXPECT_TRUE(rows["p00000"].R.has_value());
  const Json prov = Json::parse(ReadFile(ProvenancePath(o.out)));
  EXPECT_EQ(prov["status"], "complete");
  EXPECT_EQ(prov["method"]["name"], "misbehaving");
  EXPECT_EQ(prov["method"]["options"]["crop"], 64);
  EXPECT_EQ(prov["pairs"]["sha256"], list.sha256);
  EXPECT_EQ(prov["threads"], 2);
  EXPECT_TRUE(prov.contains("git_revision"));
  EXPECT_TRUE(prov.contains("machine"));
  EXPECT_FALSE(prov["end_time"].is_null());
}

TEST(Runner, OneAndTwoThreadsGiveTheSameRows) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 20);
  const RunMethod m = Builtin("random");
  RunOptions o1, o2;
  o1.out = tmp / "t1.csv";
  o2.out = tmp / "t2.csv";
  o2.threads = 2;
  RunPairs(list, m, o1);
  RunPairs(list, m, o2);
  const auto a = RowsWithoutTime(o1.out), b = RowsWithoutTime(o2.out);
  EXPECT_EQ(a.size(), 20u);
  EXPECT_EQ(a, b);
}

TEST(Runner, SlowPairsPastTheTimeLimitAreErrors) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 2);
  const RunMethod m = Builtin("random", {"delay_ms=60"});
  RunOptions o;
  o.out = tmp / "r.csv";
  o.time_limit_s = 0.02;
  RunPairs(list, m, o);
  for (const auto& r : ReadResults(o.out).rows) {
    EXPECT_EQ(r.status, Status::kError);
    EXPECT_NE(r.message.find("time limit"), std::string::npos) << r.message;
  }
}

TEST(Runner, ResumeRepairsATornLineAndRefusesOtherRuns) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 10);
  const RunMethod m = Builtin("random");
  RunOptions full;
  full.out = tmp / "full.csv";
  RunPairs(list, m, full);

  RunOptions part = full;
  part.out = tmp / "part.csv";
  part.limit = 4;
  RunSummary s = RunPairs(list, m, part);
  EXPECT_EQ(s.ran, 4u);
  // A torn last line, as a killed run leaves it.
  std::string text = ReadFile(part.out);
  WriteFileAtomic(part.out, text + "p00009,0.1 0.2");
  part.limit = -1;
  EXPECT_THROW(RunPairs(list, m, part), UsageError);  // exists, no --resume
  part.resume = true;
  s = RunPairs(list, m, part);
  EXPECT_EQ(s.already_done, 4u);
  EXPECT_EQ(s.ran, 6u);
  EXPECT_EQ(ReadResults(part.out).truncated_tail_bytes, 0u);
  EXPECT_EQ(RowsWithoutTime(part.out), RowsWithoutTime(full.out));
  const Json prov = Json::parse(ReadFile(ProvenancePath(part.out)));
  EXPECT_EQ(prov["sessions"].size(), 2u);

  // Other options, another method, another shard: refused, saying why.
  const RunMethod other = Builtin("random", {"seed=2"});
  EXPECT_NE(ErrorOf([&] { RunPairs(list, other, part); }).find("options"), std::string::npos);
  const RunMethod ident = Builtin("identity");
  EXPECT_NE(ErrorOf([&] { RunPairs(list, ident, part); }).find("method"), std::string::npos);
  RunOptions sharded = part;
  sharded.shard_count = 2;
  EXPECT_NE(ErrorOf([&] { RunPairs(list, m, sharded); }).find("shard"), std::string::npos);
}

// A run made before an option existed has no value for it in its provenance: it resumes while
// this run leaves the option at its default (the behaviour the earlier run had), and is refused
// once the option is set.
TEST(Runner, ResumeTakesAnOptionAddedSinceAsItsDefault) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 6);
  const RunMethod m = Builtin("random");
  RunOptions o;
  o.out = tmp / "r.csv";
  o.limit = 2;
  RunPairs(list, m, o);
  // As an older build wrote it: without delay_ms.
  Json prov = Json::parse(ReadFile(ProvenancePath(o.out)));
  ASSERT_TRUE(prov["method"]["options"].contains("delay_ms"));
  prov["method"]["options"].erase("delay_ms");
  WriteFileAtomic(ProvenancePath(o.out), prov.dump(2));
  o.limit = -1;
  o.resume = true;
  const RunMethod slow = Builtin("random", {"delay_ms=1"});
  EXPECT_NE(ErrorOf([&] { RunPairs(list, slow, o); }).find("delay_ms"), std::string::npos);
  const RunSummary s = RunPairs(list, m, o);
  EXPECT_EQ(s.already_done, 2u);
  EXPECT_EQ(s.ran, 4u);
}

// An option that changes only speed (affects_results = false, as LibTorch's `threads`) may
// differ between the sessions of one results file; the others may not.
TEST(Runner, ResumeAcceptsAnotherValueOfASpeedOnlyOption) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 6);
  auto with_threads = [](int64_t threads) {
    RunMethod m = Builtin("random");
    OptionSpec t = OptionSpec::Int("threads", 0, "threads", 0, 8);
    t.affects_results = false;
    m.info.options.push_back(t);
    Options o("random", m.info.options);
    o.Set("threads", threads);
    m.options = o;
    return m;
  };
  RunOptions o;
  o.out = tmp / "r.csv";
  o.limit = 2;
  RunPairs(list, with_threads(1), o);
  o.limit = -1;
  o.resume = true;
  const RunSummary s = RunPairs(list, with_threads(2), o);
  EXPECT_EQ(s.already_done, 2u);
  EXPECT_EQ(s.ran, 4u);
  const Json prov = Json::parse(ReadFile(ProvenancePath(o.out)));
  EXPECT_EQ(prov["method"]["options"]["threads"], 2);  // recorded all the same
  RunMethod seeded = with_threads(2);
  seeded.options.Set("seed", 5);
  EXPECT_NE(ErrorOf([&] { RunPairs(list, seeded, o); }).find("options"), std::string::npos);
}

// A method's input files (MethodInfo::input_files: a learned method's weights) are recorded by
// content; a results file made with other contents at the same path is neither resumed nor
// merged with, while a provenance from before they were recorded resumes.
// A MethodInfo::input_files that lists these {name, path} files whatever the options.
std::function<std::vector<std::pair<std::string, std::string>>(const Options&)> ListsInputs(
    std::vector<std::pair<std::string, std::string>> files) {
  return [files](const Options&) { return files; };
}

TEST(Runner, ResumeAndMergeRefuseResultsOfOtherInputFileContents) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 6);
  const std::filesystem::path weights = tmp / "weights.pt";
  WriteFileAtomic(weights, "first weights");
  RunMethod m = Builtin("random");
  m.info.input_files = ListsInputs({{"weights", weights.string()}});
  RunOptions o;
  o.out = tmp / "r.csv";
  o.limit = 2;
  RunPairs(list, m, o);
  const Json prov = Json::parse(ReadFile(ProvenancePath(o.out)));
  EXPECT_EQ(prov["method"]["inputs"]["weights"]["sha256"], Sha256Hex("first weights"));
  EXPECT_EQ(prov["method"]["inputs"]["weights"]["path"], weights.string());

  o.limit = -1;
  o.resume = true;
  WriteFileAtomic(weights, "retrained weights");
  const std::string e = ErrorOf([&] { RunPairs(list, m, o); });
  EXPECT_NE(e.find("input files"), std::string::npos) << e;
  EXPECT_NE(e.find(Sha256Hex("first weights")), std::string::npos) << e;
  EXPECT_EQ(ReadResults(o.out).rows.size(), 2u);  // nothing written

  // A provenance without method.inputs (an older build's) cannot be checked, and resumes.
  Json old = prov;
  old["method"].erase("inputs");
  WriteFileAtomic(ProvenancePath(o.out), old.dump(2));
  const RunSummary s = RunPairs(list, m, o);
  EXPECT_EQ(s.already_done, 2u);
  EXPECT_EQ(s.ran, 4u);

  // Two shards of one list made with other weights are not merged.
  RunOptions a;
  a.out = tmp / "s0.csv";
  a.shard_count = 2;
  RunOptions b = a;
  b.out = tmp / "s1.csv";
  b.shard_index = 1;
  RunPairs(list, m, a);
  WriteFileAtomic(weights, "first weights");
  RunPairs(list, m, b);
  const std::string me = ErrorOf([&] {
    MergeShards({a.out, b.out}, tmp / "merged.csv", list.source);
  });
  EXPECT_NE(me.find("method.inputs"), std::string::npos) << me;
  EXPECT_FALSE(std::filesystem::exists(tmp / "merged.csv"));
}

// An input file that a method lists since a run was made (the learned methods' config.json,
// added after their weights) is not in that run's provenance and cannot be checked: the run
// resumes, and the files it did record are still checked; the resumed run records both.
TEST(Runner, ResumeChecksTheInputFilesThePreviousRunRecordedAndNoOthers) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 6);
  const std::filesystem::path weights = tmp / "weights.pt", config = tmp / "config.json";
  WriteFileAtomic(weights, "weights");
  WriteFileAtomic(config, "config");
  RunMethod m = Builtin("random");
  m.info.input_files = ListsInputs({{"weights", weights.string()}});
  RunOptions o;
  o.out = tmp / "r.csv";
  o.limit = 2;
  RunPairs(list, m, o);
  m.info.input_files = ListsInputs({{"weights", weights.string()}, {"config", config.string()}});
  o.limit = 4;
  o.resume = true;
  const RunSummary s = RunPairs(list, m, o);
  EXPECT_EQ(s.already_done, 2u);
  EXPECT_EQ(s.ran, 2u);
  const Json prov = Json::parse(ReadFile(ProvenancePath(o.out)));
  EXPECT_EQ(prov["method"]["inputs"]["config"]["sha256"], Sha256Hex("config"));
  // Now recorded, the config is checked like the weights.
  o.limit = -1;
  WriteFileAtomic(config, "other sizes");
  const std::string e = ErrorOf([&] { RunPairs(list, m, o); });
  EXPECT_NE(e.find(Sha256Hex("config")), std::string::npos) << e;
  EXPECT_EQ(ReadResults(o.out).rows.size(), 4u);
  // A file the previous run recorded but this method no longer lists is a mismatch.
  WriteFileAtomic(config, "config");
  m.info.input_files = ListsInputs({{"config", config.string()}});
  EXPECT_NE(ErrorOf([&] { RunPairs(list, m, o); }).find("input files"), std::string::npos);
  EXPECT_EQ(ReadResults(o.out).rows.size(), 4u);
}

class StopAfter : public Method {
 public:
  explicit StopAfter(std::atomic<int>* n) : n_(n) {}
  Prediction Predict(const PairInput&) override {
    if (++*n_ == 3) RequestStop();
    return {};
  }
  std::atomic<int>* n_;
};

TEST(Runner, AStopRequestFinishesInFlightPairsAndReportsInterruption) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 10);
  std::atomic<int> n{0};
  RunMethod m = MisbehavingMethod();
  m.create = [&n] { return std::make_unique<StopAfter>(&n); };
  RunOptions o;
  o.out = tmp / "r.csv";
  o.threads = 2;
  const RunSummary s = RunPairs(list, m, o);
  ClearStopRequest();
  EXPECT_TRUE(s.interrupted);
  EXPECT_GE(s.ran, 3u);
  EXPECT_LE(s.ran, 4u);
  EXPECT_EQ(ReadResults(o.out).rows.size(), s.ran);
  EXPECT_EQ(Json::parse(ReadFile(ProvenancePath(o.out)))["status"], "interrupted");
}

TEST(Runner, AnInternallyParallelMethodGetsOneInstanceAndOnePairAtATime) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 6);
  std::atomic<int> instances{0}, in_flight{0}, max_in_flight{0};
  struct Counting : Method {
    std::atomic<int>*in_flight, *max_in_flight;
    Prediction Predict(const PairInput&) override {
      const int n = ++*in_flight;
      int m = max_in_flight->load();
      while (n > m && !max_in_flight->compare_exchange_weak(m, n)) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      --*in_flight;
      return {};
    }
  };
  RunMethod m = MisbehavingMethod();
  m.info.internally_parallel = true;
  m.create = [&] {
    ++instances;
    auto c = std::make_unique<Counting>();
    c->in_flight = &in_flight;
    c->max_in_flight = &max_in_flight;
    return c;
  };
  RunOptions o;
  o.out = tmp / "r.csv";
  o.threads = 4;
  EXPECT_EQ(RunPairs(list, m, o).ran, 6u);
  EXPECT_EQ(instances, 1);
  EXPECT_EQ(max_in_flight, 1);
  EXPECT_EQ(Json::parse(ReadFile(ProvenancePath(o.out)))["threads"], 1);
}

TEST(Runner, AMissingImageStopsTheRunNamingTheFile) {
  TempDir tmp;
  const PairList list = WriteRunnablePairList(tmp.path(), 3);
  std::filesystem::remove(tmp / list.pairs[1].query.image);
  RunOptions o;
  o.out = tmp / "r.csv";
  const std::string e = ErrorOf([&] { RunPairs(list, MisbehavingMethod(), o); });
  EXPECT_NE(e.find(list.pairs[1].query.image), std::string::npos) << e;
  EXPECT_EQ(Json::parse(ReadFile(ProvenancePath(o.out)))["status"], "failed");
}

TEST(Progress, PlainLinesWhenNotATerminal) {
  std::ostringstream s;
  Progress p(&s, false, 0.0, 4, "grop run");
  for (int i = 0; i < 4; ++i) p.Add(i == 2);
  p.Finish();
  EXPECT_NE(s.str().find("grop run: 4/4 pairs (100%)"), std::string::npos) << s.str();
  EXPECT_NE(s.str().find("1 error"), std::string::npos) << s.str();
  EXPECT_EQ(s.str().find('\r'), std::string::npos);
  std::ostringstream t;
  Progress bar(&t, true, 0.0, 4, "grop run");
  bar.Add(false);
  bar.Finish();
  EXPECT_NE(t.str().find("\r"), std::string::npos);
  EXPECT_NE(t.str().find("[#######....."), std::string::npos) << t.str();
}

}  // namespace
}  // namespace grop
