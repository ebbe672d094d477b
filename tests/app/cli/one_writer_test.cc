// One writer per output (issue 47), end to end: two `grop run`s of one results file (the second
// with --resume, as from a second terminal), two sweeps of one folder, a merge or a report whose
// output another process holds: the second stops at once with one line naming the output and the
// holder, exit 2, and writes nothing; a killed holder blocks nobody; shards into their own files
// run side by side. (`grop train` into one folder: tests/app/cli/train_cli_test.cc.)
#include <gtest/gtest.h>
#include <signal.h>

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
using testing::RunGrop;
using testing::SpawnGrop;
using testing::TempDir;
using testing::WaitForAtMost;

int Lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

class OneWriter : public ::testing::Test {
 protected:
  void SetUp() override { testing::WriteRunnablePairList(tmp.path(), kPairs); }
  std::vector<std::string> Run(const std::string& out, std::vector<std::string> extra = {}) const {
    std::vector<std::string> a = {"run",
                                  "--pairs",
                                  (tmp / "pairs.json").string(),
                                  "--out",
                                  (tmp / out).string(),
                                  "--threads",
                                  "1",
                                  "--method",
                                  "random",
                                  "--set",
                                  "delay_ms=40"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  // Starts `args` and waits until `out` has `rows` rows.
  int StartAndWaitForRows(const std::vector<std::string>& args, const std::filesystem::path& out,
                          size_t rows, const std::string& log) {
    const int pid = SpawnGrop(args, tmp / (log + ".out"), tmp / (log + ".err"));
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (CompleteRows(out) < rows && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(5ms);
    return pid;
  }
  static void ExpectRefusal(const testing::ProcessResult& r, const std::filesystem::path& output,
                            int holder) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(output.string() + ": another process is writing it (pid " +
                         std::to_string(holder) + ", "),
              std::string::npos)
        << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
  }
  static constexpr int kPairs = 30;
  TempDir tmp;
};

TEST_F(OneWriter, ASecondRunOfTheSameResultsFileStopsAtOnceAndTheFirstFinishesAlone) {
  // 200 ms a pair: the first run lasts 6 s, long past the two refusals on a loaded machine.
  const int pid =
      StartAndWaitForRows(Run("r.csv", {"--set", "delay_ms=200"}), tmp / "r.csv", 2, "first");
  const auto again = RunGrop(Run("r.csv", {"--set", "delay_ms=200", "--resume"}));
  const auto fresh = RunGrop(Run("r.csv", {"--set", "delay_ms=200"}));
  const size_t rows_meanwhile = CompleteRows(tmp / "r.csv");
  EXPECT_EQ(WaitForAtMost(pid, 60), 0) << ReadFile(tmp / "first.err");
  ExpectRefusal(again, tmp / "r.csv", pid);
  ExpectRefusal(fresh, tmp / "r.csv", pid);
  EXPECT_LT(rows_meanwhile, size_t{kPairs});  // the refusals came while the first still ran
  const ResultsFile r = ReadResults(tmp / "r.csv");
  EXPECT_EQ(r.rows.size(), size_t{kPairs});  // each pair once: grop eval takes it
  const auto eval = RunGrop(
      {"eval", "--pairs", (tmp / "pairs.json").string(), "--results", (tmp / "r.csv").string()});
  EXPECT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_EQ(Json::parse(ReadFile(tmp / "r.json"))["sessions"].size(), 1u);
  EXPECT_FALSE(std::filesystem::exists(tmp / "r.csv.lock"));
}

TEST_F(OneWriter, ARunKilledWithSigkillDoesNotBlockItsResume) {
  const int pid = StartAndWaitForRows(Run("r.csv"), tmp / "r.csv", 2, "first");
  ::kill(pid, SIGKILL);
  WaitForAtMost(pid, 30);
  EXPECT_TRUE(std::filesystem::exists(tmp / "r.csv.lock"));  // stale, not held
  const auto r = RunGrop(Run("r.csv", {"--resume"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadResults(tmp / "r.csv").rows.size(), size_t{kPairs});
  EXPECT_FALSE(std::filesystem::exists(tmp / "r.csv.lock"));
}

TEST_F(OneWriter, ShardsIntoTheirOwnFilesRunSideBySide) {
  const int a = SpawnGrop(Run("s0.csv", {"--shard", "0/2"}), tmp / "a.out", tmp / "a.err");
  const int b = SpawnGrop(Run("s1.csv", {"--shard", "1/2"}), tmp / "b.out", tmp / "b.err");
  EXPECT_EQ(WaitForAtMost(a, 60), 0) << ReadFile(tmp / "a.err");
  EXPECT_EQ(WaitForAtMost(b, 60), 0) << ReadFile(tmp / "b.err");
  const auto m = RunGrop({"merge", "--out", (tmp / "all.csv").string(), (tmp / "s0.csv").string(),
                          (tmp / "s1.csv").string()});
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_EQ(ReadResults(tmp / "all.csv").rows.size(), size_t{kPairs});
}

TEST_F(OneWriter, ASecondSweepOfTheSameFolderStopsAtOnce) {
  const Json spec = {{"format", "grop-sweep"},
                     {"version", 1},
                     {"name", "twice"},
                     {"out", (tmp / "sweep").string()},
                     {"methods", {{{"name", "random"}, {"options", {{"delay_ms", 20}}}}}},
                     {"pairs", {(tmp / "pairs.json").string()}},
                     {"run", {{"threads", 1}}},
                     {"report", {{"seed", 1}, {"bootstrap", 20}}}};
  testing::WriteText(tmp / "spec.json", spec.dump());
  const int pid = SpawnGrop({"sweep", (tmp / "spec.json").string()}, tmp / "o.txt", tmp / "e.txt");
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!std::filesystem::exists(tmp / "sweep.lock") &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(5ms);
  const auto second = RunGrop({"sweep", (tmp / "spec.json").string()});
  const auto plan = RunGrop({"sweep", (tmp / "spec.json").string(), "--plan"});  // reads only
  EXPECT_EQ(WaitForAtMost(pid, 60), 0) << ReadFile(tmp / "e.txt");
  ExpectRefusal(second, tmp / "sweep", pid);
  EXPECT_EQ(plan.exit_code, 0) << plan.err;
  EXPECT_TRUE(std::filesystem::exists(tmp / "sweep" / "report" / "leaderboard.csv"));
}

TEST_F(OneWriter, MergeAndReportRefuseAnOutputAnotherProcessHolds) {
  ASSERT_EQ(RunGrop(Run("r.csv", {"--set", "delay_ms=0"})).exit_code, 0);
  {
    const OutputLock held = OutputLock::Acquire(tmp / "all.csv");
    ExpectRefusal(RunGrop({"merge", "--out", (tmp / "all.csv").string(), (tmp / "r.csv").string()}),
                  tmp / "all.csv", ::getpid());
  }
  EXPECT_FALSE(std::filesystem::exists(tmp / "all.csv"));
  {
    const OutputLock held = OutputLock::Acquire(tmp / "report");
    ExpectRefusal(RunGrop({"report", "--results", (tmp / "r.csv").string(), "--out",
                           (tmp / "report").string(), "--no-plots"}),
                  tmp / "report", ::getpid());
  }
  EXPECT_FALSE(std::filesystem::exists(tmp / "report" / "leaderboard.csv"));
  const auto r = RunGrop({"report", "--results", (tmp / "r.csv").string(), "--out",
                          (tmp / "report").string(), "--no-plots"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
}  // namespace grop
