// End-to-end tests of `grop run`, `grop methods` and `grop merge`: exit codes, SIGKILL and
// SIGINT with --resume (also while weights load, and under `grop sweep`), shards and merge.
#include <gtest/gtest.h>

#include <poll.h>
#include <signal.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <fstream>

#include <chrono>
#include <thread>

#include "grop/files.h"
#include "grop/results.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

using namespace std::chrono_literals;
using testing::CompleteRows;
using testing::RowsWithoutTime;
using testing::RunGrop;
using testing::SpawnGrop;
using testing::TempDir;
using testing::WaitFor;
using testing::WaitForAtMost;
using testing::WriteRunnablePairList;
using testing::WriteText;

// Waits up to `timeout_s` for the inotify watch `fd` to report an event: the kernel queues the
// event when the file is opened, however late this process is scheduled, where polling
// /proc/PID/fd for the open file missed the few milliseconds it is open on a loaded machine.
bool WaitForEvent(int fd, double timeout_s) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, static_cast<int>(timeout_s * 1000)) == 1 && (p.revents & POLLIN);
}

class RunCli : public ::testing::Test {
 protected:
  void SetUp() override { list = WriteRunnablePairList(tmp.path(), kPairs); }
  std::string Pairs() const { return (tmp / "pairs.json").string(); }
  std::vector<std::string> Run(const std::string& out, std::vector<std::string> extra) const {
    std::vector<std::string> a = {"run",       "--pairs", Pairs(), "--out", (tmp / out).string(),
                                  "--threads", "2"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  // Starts a run, waits until it has written `rows` rows, then sends `sig`.
  int StartAndSignal(const std::vector<std::string>& args, const std::string& out, size_t rows,
                     int sig) {
    const int pid = SpawnGrop(args, tmp / "o.txt", tmp / "e.txt");
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (CompleteRows(tmp / out) < rows && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(5ms);
    ::kill(pid, sig);
    return WaitFor(pid);
  }
  static constexpr int kPairs = 30;
  TempDir tmp;
  PairList list;
};

TEST_F(RunCli, UsageErrorsExitTwoWithOneLine) {
  struct Case {
    std::vector<std::string> extra;
    std::string want;
  };
  for (const Case& c :
       std::vector<Case>{{{"--method", "nope"}, "unknown method 'nope' (known: "},
                         {{"--method", "random", "--set", "bogus=1"}, "has no option 'bogus'"},
                         {{"--method", "random", "--set", "seed=x"}, "expected an integer"},
                         {{"--method", "random", "--shard", "2/2"}, "--shard"},
                         {{"--method", "random", "--threads", "-1"}, "--threads"}}) {
    const auto r = RunGrop(Run("r.csv", c.extra));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.want), std::string::npos) << r.err;
  }
  WriteText(tmp / "opts.json", R"({"seed": "three"})");
  auto r = RunGrop(Run("r.csv", {"--method", "random", "--options", (tmp / "opts.json").string()}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("expected an integer"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "r.csv"));  // nothing ran
  ASSERT_EQ(RunGrop(Run("r.csv", {"--method", "identity", "--limit", "2"})).exit_code, 0);
  r = RunGrop(Run("r.csv", {"--method", "identity"}));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
}

// A method's weights file that is not what it needs (another network's, truncated ONNX or
// LibTorch, a tensor of the wrong shape) is one line naming the file and what is wrong, exit 2,
// before anything is written.
TEST_F(RunCli, BadWeightsFilesExitTwoNamingTheFileAndWriteNothing) {
  GROP_SKIP_WITHOUT_TORCH();
  const std::string src = GROP_SOURCE_DIR;
  const std::string lg = src + "/nets/weights/lighterglue_L3.onnx";
  std::string onnx;
  {
    std::ifstream in(src + "/nets/weights/xfeat.onnx", std::ios::binary);
    onnx.assign(std::istreambuf_iterator<char>(in), {});
  }
  WriteText(tmp / "cut.onnx", onnx.substr(0, onnx.size() / 3));
  // A regress training's weights cut short, with its config.json beside them.
  std::filesystem::create_directories(tmp / "regress");
  std::filesystem::copy_file(src + "/methods/weights/regress-grop-synth/config.json",
                             tmp / "regress" / "config.json");
  std::string pt;
  {
    std::ifstream in(src + "/methods/weights/regress-grop-synth/weights.pt", std::ios::binary);
    pt.assign(std::istreambuf_iterator<char>(in), {});
  }
  WriteText(tmp / "regress" / "weights.pt", pt.substr(0, pt.size() / 2));
  struct Case {
    std::vector<std::string> extra;
    std::string file, want;
  };
  for (const Case& c : std::vector<Case>{
           {{"--method", "xfeat-lg", "--set", "xfeat_weights=" + lg}, lg, "Conv nodes"},
           {{"--method", "xfeat-lg", "--set", "lighterglue_weights=" + (tmp / "cut.onnx").string()},
            (tmp / "cut.onnx").string(),
            "not a complete ONNX model"},
           {{"--method", "xfeat-dense", "--set", "xfeat_weights=" + (tmp / "cut.onnx").string()},
            (tmp / "cut.onnx").string(),
            "not a complete ONNX model"},
           {{"--method", "regress", "--set",
             "weights=" + (tmp / "regress" / "weights.pt").string()},
            (tmp / "regress" / "weights.pt").string(),
            ""}}) {
    const auto r = RunGrop(Run("w.csv", c.extra));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.file), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.want), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp / "w.csv"));
    EXPECT_FALSE(std::filesystem::exists(tmp / "w.json"));
  }
}

TEST_F(RunCli, MethodsListsOptionsWithTypesDefaultsAndHelp) {
  const auto r = RunGrop({"methods", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = Json::parse(r.out);
  bool found = false;
  for (const auto& m : j) {
    if (m["name"] != "random") continue;
    found = true;
    EXPECT_EQ(m["options"][0]["name"], "seed");
    EXPECT_EQ(m["options"][0]["type"], "int");
    EXPECT_EQ(m["options"][0]["default"], 0);
    EXPECT_FALSE(m["options"][0]["help"].get<std::string>().empty());
  }
  EXPECT_TRUE(found) << r.out;
  const auto t = RunGrop({"methods"});
  EXPECT_NE(t.out.find("delay_ms (int, default 0)"), std::string::npos) << t.out;
}

TEST_F(RunCli, RunWritesResultsProvenanceAndEvalAcceptsThem) {
  const auto r = RunGrop(Run("r.csv", {"--method", "random", "--set", "seed=4"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("30/30 pairs"), std::string::npos) << r.err;  // plain progress line
  const Json prov = Json::parse(ReadFile(tmp / "r.json"));
  EXPECT_EQ(prov["method"]["options"]["seed"], 4);
  EXPECT_EQ(prov["status"], "complete");
  const auto e =
      RunGrop({"eval", "--pairs", Pairs(), "--results", (tmp / "r.csv").string(), "--json"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(Json::parse(e.out)["n"], kPairs);
  EXPECT_EQ(Json::parse(e.out)["failures"], 0);
}

// `grop run --threads N` bounds an internally parallel method's own threads too: a LibTorch
// method whose `threads` is left at 0 ("every core") runs, and records, N; a value set stays.
TEST_F(RunCli, TheRunsThreadBudgetBoundsALearnedMethodsOwnThreads) {
  GROP_SKIP_WITHOUT_TORCH();
  auto threads_of = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> a = {"run",      "--pairs", Pairs(),   "--out", (tmp / out).string(),
                                  "--method", "regress", "--limit", "1"};
    a.insert(a.end(), extra.begin(), extra.end());
    const auto r = RunGrop(a);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return Json::parse(ReadFile(
        tmp / (out.substr(0, out.size() - 4) + ".json")))["method"]["options"]["threads"]
        .get<int>();
  };
  EXPECT_EQ(threads_of("a.csv", {"--threads", "1"}), 1);
  EXPECT_EQ(threads_of("b.csv", {"--threads", "1", "--set", "threads=2"}), 2);
  EXPECT_EQ(threads_of("c.csv", {}), 0);  // no budget given: every core, as before
}

TEST_F(RunCli, ResumeAfterSigkillEqualsAnUninterruptedRun) {
  const std::vector<std::string> m = {"--method", "random", "--set", "delay_ms=20"};
  ASSERT_EQ(RunGrop(Run("full.csv", m)).exit_code, 0);
  const int code = StartAndSignal(Run("killed.csv", m), "killed.csv", 6, SIGKILL);
  EXPECT_EQ(code, 128 + SIGKILL);
  const size_t before = CompleteRows(tmp / "killed.csv");
  EXPECT_LT(before, static_cast<size_t>(kPairs));
  auto resume = Run("killed.csv", m);
  resume.push_back("--resume");
  const auto r = RunGrop(resume);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(RowsWithoutTime(tmp / "killed.csv"), RowsWithoutTime(tmp / "full.csv"));
  EXPECT_EQ(ReadResults(tmp / "killed.csv").rows.size(), static_cast<size_t>(kPairs));
}

TEST_F(RunCli, CtrlCStopsCleanlyAndResumeFinishes) {
  const std::vector<std::string> m = {"--method", "random", "--set", "delay_ms=20"};
  const int code = StartAndSignal(Run("r.csv", m), "r.csv", 4, SIGINT);
  EXPECT_EQ(code, 130) << ReadFile(tmp / "e.txt");
  EXPECT_NE(ReadFile(tmp / "e.txt").find("--resume"), std::string::npos);
  const ResultsFile rf = ReadResults(tmp / "r.csv");
  EXPECT_EQ(rf.truncated_tail_bytes, 0u);
  EXPECT_LT(rf.rows.size(), static_cast<size_t>(kPairs));
  EXPECT_EQ(Json::parse(ReadFile(tmp / "r.json"))["status"], "interrupted");
  auto resume = Run("r.csv", m);
  resume.push_back("--resume");
  ASSERT_EQ(RunGrop(resume).exit_code, 0);
  EXPECT_EQ(ReadResults(tmp / "r.csv").rows.size(), static_cast<size_t>(kPairs));
}

// SIGTERM while a learned method reads its weights: no pair runs, the provenance says
// "interrupted" and exit is 130; --resume then runs the pairs. The signal is sent when grop first
// opens the weights (a private copy, so that no other test's reads count): the provenance's
// sha256 of them, then the load of `ours`' 18 MB, and the network's construction all come
// before the runner's last stop check, tens of milliseconds to land in.
TEST_F(RunCli, SigtermWhileWeightsLoadStopsBeforeAnyPair) {
  GROP_SKIP_WITHOUT_TORCH();
  const std::filesystem::path shipped = GROP_SOURCE_DIR "/methods/weights/ours-grop-synth";
  std::filesystem::create_directories(tmp / "w");
  for (const char* f : {"weights.pt", "config.json"})
    std::filesystem::copy_file(shipped / f, tmp / "w" / f);
  const std::filesystem::path weights = tmp / "w" / "weights.pt";
  const int watch = ::inotify_init1(IN_CLOEXEC);
  ASSERT_GE(watch, 0);
  ASSERT_GE(::inotify_add_watch(watch, weights.c_str(), IN_OPEN), 0);
  const std::vector<std::string> m = {"--method", "ours",  "--limit",
                                      "4",        "--set", "weights=" + weights.string()};
  const int pid = SpawnGrop(Run("r.csv", m), tmp / "o.txt", tmp / "e.txt");
  const bool caught = WaitForEvent(watch, 60);
  ::kill(pid, SIGTERM);
  ::close(watch);
  const int code = WaitForAtMost(pid, 60);
  ASSERT_TRUE(caught) << "grop never opened the weights: " << ReadFile(tmp / "e.txt");
  EXPECT_EQ(code, 130) << ReadFile(tmp / "e.txt");
  EXPECT_EQ(ReadResults(tmp / "r.csv").rows.size(), 0u);
  EXPECT_EQ(Json::parse(ReadFile(tmp / "r.json"))["status"], "interrupted");
  auto resume = Run("r.csv", m);
  resume.push_back("--resume");
  const auto r = RunGrop(resume);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadResults(tmp / "r.csv").rows.size(), 4u);
  EXPECT_EQ(Json::parse(ReadFile(tmp / "r.json"))["status"], "complete");
}

// SIGTERM while the LibTorch module loads: `grop run` of a learned method opens the module (and
// LibTorch with it, about a second; grop/torch_module.h) after main has blocked the signals, so
// this one waits until the command's guard is up and stops the run cleanly instead of killing it
// (the default action, exit 143).
TEST_F(RunCli, SigtermWhileLibTorchLoadsStopsCleanly) {
  GROP_SKIP_WITHOUT_TORCH();
  const int pid = SpawnGrop(Run("r.csv", {"--method", "regress", "--limit", "4"}), tmp / "o.txt",
                            tmp / "e.txt");
  const auto loading = [&] {
    std::ifstream f("/proc/" + std::to_string(pid) + "/maps");
    const std::string maps((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    return maps.find("grop_torch_methods.so") != std::string::npos;
  };
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!loading() && std::chrono::steady_clock::now() < deadline &&
         !std::filesystem::exists(tmp / "r.json"))
    std::this_thread::sleep_for(100us);
  ASSERT_TRUE(loading()) << "the module was never seen loading";
  ::kill(pid, SIGTERM);
  EXPECT_EQ(WaitForAtMost(pid, 30), 130) << ReadFile(tmp / "e.txt");
  EXPECT_EQ(ReadResults(tmp / "r.csv").rows.size(), 0u);
  EXPECT_EQ(Json::parse(ReadFile(tmp / "r.json"))["status"], "interrupted");
}

// `grop` opens the LibTorch module only for the methods that need it: with GROP_TORCH_MODULE
// pointing nowhere, a classical method runs and `grop --help` still lists `grop train`, while a
// learned method, `grop train` and `grop methods` stop with one line naming the path.
TEST_F(RunCli, OnlyTheLearnedMethodsLoadTheLibTorchModule) {
  GROP_SKIP_WITHOUT_TORCH();
  const std::string missing = (tmp / "no-such-module.so").string();
  ::setenv("GROP_TORCH_MODULE", missing.c_str(), 1);
  auto r = RunGrop(Run("r.csv", {"--method", "identity", "--limit", "2"}));
  const auto help = RunGrop({"--help"});
  const auto ours = RunGrop(Run("o.csv", {"--method", "ours", "--limit", "2"}));
  const auto train = RunGrop({"train", "--help"});
  const auto methods = RunGrop({"methods"});
  ::unsetenv("GROP_TORCH_MODULE");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadResults(tmp / "r.csv").rows.size(), 2u);
  EXPECT_EQ(help.exit_code, 0) << help.err;
  EXPECT_NE(help.out.find("train"), std::string::npos) << help.out;
  for (const auto* c : {&ours, &train, &methods}) {
    EXPECT_EQ(c->exit_code, 1) << c->err;
    EXPECT_NE(c->err.find(missing + ": no such file"), std::string::npos) << c->err;
    EXPECT_EQ(std::count(c->err.begin(), c->err.end(), '\n'), 1) << c->err;
  }
  EXPECT_FALSE(std::filesystem::exists(tmp / "o.csv"));
}

// `grop sweep` stops as `grop run` does: SIGTERM in the middle of its first job keeps that job's
// rows with provenance "interrupted", starts no other job, exits 130; running it again finishes
// every job with no row lost.
TEST_F(RunCli, SigtermStopsASweepCleanlyAndRunningItAgainFinishes) {
  const Json spec = {{"format", "grop-sweep"},
                     {"version", 1},
                     {"name", "stop"},
                     {"out", (tmp / "sweep").string()},
                     {"methods",
                      {{{"name", "random"}, {"options", {{"delay_ms", 30}}}},
                       {{"name", "identity"}, {"options", Json::object()}}}},
                     {"pairs", {Pairs()}},
                     {"run", {{"threads", 1}}},
                     {"report", {{"seed", 1}, {"bootstrap", 20}}}};
  WriteText(tmp / "spec.json", spec.dump());
  auto results = [&] {
    std::vector<std::filesystem::path> csv;
    std::error_code ec;
    for (const auto& e : std::filesystem::recursive_directory_iterator(tmp / "sweep", ec))
      if (e.path().extension() == ".csv" && e.path().string().find("/report") == std::string::npos)
        csv.push_back(e.path());
    return csv;
  };
  const int pid = SpawnGrop({"sweep", (tmp / "spec.json").string()}, tmp / "o.txt", tmp / "e.txt");
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while ((results().empty() || CompleteRows(results()[0]) < 4) &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(5ms);
  ::kill(pid, SIGTERM);
  EXPECT_EQ(WaitForAtMost(pid, 30), 130) << ReadFile(tmp / "e.txt");
  const std::string err = ReadFile(tmp / "e.txt");
  EXPECT_NE(err.find("run the sweep again"), std::string::npos) << err;
  const auto partial = results();
  ASSERT_EQ(partial.size(), 1u);  // the second job never started
  const ResultsFile before = ReadResults(partial[0]);
  EXPECT_LT(before.rows.size(), static_cast<size_t>(kPairs));
  EXPECT_EQ(Json::parse(ReadFile(ProvenancePath(partial[0])))["status"], "interrupted");

  const auto r = RunGrop({"sweep", (tmp / "spec.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(results().size(), 2u);
  for (const auto& f : results()) EXPECT_EQ(ReadResults(f).rows.size(), size_t{kPairs}) << f;
  std::map<std::string, std::string> after;
  for (const ResultRow& row : ReadResults(partial[0]).rows)
    after[row.pair_id] = FormatResultRow(row);
  for (const ResultRow& row : before.rows) EXPECT_EQ(after[row.pair_id], FormatResultRow(row));
  EXPECT_TRUE(std::filesystem::exists(tmp / "sweep" / "report" / "leaderboard.csv"));
}

TEST_F(RunCli, ShardsMergedEqualTheFullRunAndMergeRefusesBadSets) {
  const std::vector<std::string> m = {"--method", "random", "--set", "seed=1"};
  ASSERT_EQ(RunGrop(Run("full.csv", m)).exit_code, 0);
  std::vector<std::string> files;
  for (const std::string i : {"0", "1", "2"}) {
    const std::string name = "s" + i + ".csv";
    auto a = Run(name, m);
    a.insert(a.end(), {"--shard", i + "/3"});
    ASSERT_EQ(RunGrop(a).exit_code, 0);
    files.push_back((tmp / name).string());
    EXPECT_EQ(ReadResults(files.back()).rows.size(), 10u);
  }
  std::vector<std::string> merge = {"merge", "--out", (tmp / "all.csv").string()};
  merge.insert(merge.end(), files.begin(), files.end());
  const auto r = RunGrop(merge);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(RowsWithoutTime(tmp / "all.csv"), RowsWithoutTime(tmp / "full.csv"));
  const Json prov = Json::parse(ReadFile(tmp / "all.json"));
  EXPECT_EQ(prov["merged_from"].size(), 3u);
  EXPECT_EQ(prov["shard"]["count"], 1);
  EXPECT_EQ(
      RunGrop({"eval", "--pairs", Pairs(), "--results", (tmp / "all.csv").string()}).exit_code, 0);

  // Shards that differ only in an option their provenance lists as speed only (LibTorch's
  // threads, OptionSpec::affects_results) merge; differing in it otherwise, they do not.
  for (int i = 0; i < 3; ++i) {
    Json p = Json::parse(ReadFile(tmp / ("s" + std::to_string(i) + ".json")));
    p["method"]["options"]["threads"] = i + 1;
    p["method"]["speed_only_options"] = Json::array({"threads"});
    WriteFileAtomic(tmp / ("t" + std::to_string(i) + ".json"), p.dump(2));
    std::filesystem::copy_file(files[i], tmp / ("t" + std::to_string(i) + ".csv"));
  }
  const auto t = RunGrop({"merge", "--out", (tmp / "t.csv").string(), (tmp / "t0.csv").string(),
                          (tmp / "t1.csv").string(), (tmp / "t2.csv").string()});
  EXPECT_EQ(t.exit_code, 0) << t.err;
  Json t1 = Json::parse(ReadFile(tmp / "t1.json"));
  t1["method"].erase("speed_only_options");
  WriteFileAtomic(tmp / "t1.json", t1.dump(2));
  const auto u = RunGrop({"merge", "--out", (tmp / "u.csv").string(), (tmp / "t0.csv").string(),
                          (tmp / "t1.csv").string(), (tmp / "t2.csv").string()});
  EXPECT_EQ(u.exit_code, 1);
  EXPECT_NE(u.err.find("options"), std::string::npos) << u.err;

  // Incomplete: a shard missing.
  auto e = RunGrop({"merge", "--out", (tmp / "bad.csv").string(), files[0], files[1]});
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.err.find("do not cover"), std::string::npos) << e.err;
  // Overlap: shard 0 twice (a copy with its provenance).
  std::filesystem::copy_file(files[0], tmp / "copy.csv");
  std::filesystem::copy_file(tmp / "s0.json", tmp / "copy.json");
  e = RunGrop({"merge", "--out", (tmp / "bad.csv").string(), files[0], files[1], files[2],
               (tmp / "copy.csv").string()});
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.err.find("overlap"), std::string::npos) << e.err;
  // Other options.
  auto other = Run("other.csv", {"--method", "random", "--set", "seed=2", "--shard", "2/3"});
  ASSERT_EQ(RunGrop(other).exit_code, 0);
  e = RunGrop({"merge", "--out", (tmp / "bad.csv").string(), files[0], files[1],
               (tmp / "other.csv").string()});
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.err.find("options"), std::string::npos) << e.err;
  EXPECT_EQ(testing::CountLines(e.err), 1) << e.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "bad.csv"));
}

}  // namespace
}  // namespace grop
