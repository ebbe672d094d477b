// The `exec` method: command splitting, and grop run with Python plugins that behave (the example
// in examples/) and that crash, hang, print garbage or answer a wrong R, or are stopped (SIGTERM,
// SIGINT) while they start or work on a pair.
#include "grop/exec_method.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <map>
#include <regex>
#include <thread>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/results.h"
#include "grop/sha256.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::CompleteRows;
using testing::ProcessExists;
using testing::RunGrop;
using testing::SpawnGrop;
using testing::TempDir;
using testing::WaitForAtMost;
using testing::WaitForText;
using testing::WriteRunnablePairList;
using testing::WriteText;
using Clock = std::chrono::steady_clock;

TEST(SplitCommandLine, SplitsLikeAShellWithoutExpansions) {
  using V = std::vector<std::string>;
  EXPECT_EQ(SplitCommandLine("python3  my.py --x 1"), (V{"python3", "my.py", "--x", "1"}));
  EXPECT_EQ(SplitCommandLine("a 'b c' \"d \\\"e\\\" $HOME\" f\\ g ''"),
            (V{"a", "b c", "d \"e\" $HOME", "f g", ""}));
  EXPECT_EQ(SplitCommandLine("x'y'\"z\""), (V{"xyz"}));
  EXPECT_THROW(SplitCommandLine("a 'b"), UsageError);
  EXPECT_THROW(SplitCommandLine("a \"b"), UsageError);
  EXPECT_THROW(SplitCommandLine("   "), UsageError);
}

class Exec : public ::testing::Test {
 protected:
  void SetUp() override { WriteRunnablePairList(tmp.path(), 6); }
  testing::ProcessResult Run(const std::string& cmd, std::vector<std::string> extra = {},
                             int threads = 2) {
    std::vector<std::string> a = {"run", "--method", "exec", "--set", "cmd=" + cmd};
    a.insert(a.end(), {"--pairs", (tmp / "pairs.json").string(), "--out", (tmp / "r.csv").string(),
                       "--threads", std::to_string(threads)});
    a.insert(a.end(), extra.begin(), extra.end());
    std::filesystem::remove(tmp / "r.csv");
    return RunGrop(a);
  }
  std::map<std::string, ResultRow> Rows() {
    std::map<std::string, ResultRow> m;
    for (const auto& r : ReadResults(tmp / "r.csv").rows) m[r.pair_id] = r;
    return m;
  }
  std::string Plugin(const std::string& mode, int every) {
    return "python3 " GROP_SOURCE_DIR "/tests/grop/misbehaving_plugin.py " + mode + " " +
           std::to_string(every);
  }
  // Pairs whose number is divisible by `every` are errors whose message has `want`; the others ok.
  void ExpectErrorsEvery(int every, const std::string& want) {
    const auto rows = Rows();
    ASSERT_EQ(rows.size(), 6u);
    for (const auto& [id, r] : rows) {
      const int n = std::stoi(id.substr(1));
      if (n % every == 0) {
        EXPECT_EQ(r.status, Status::kError) << id;
        EXPECT_NE(r.message.find(want), std::string::npos) << id << ": " << r.message;
      } else {
        EXPECT_EQ(r.status, Status::kOk) << id << ": " << r.message << " " << r.time_s;
      }
    }
  }
  TempDir tmp;
};

TEST_F(Exec, ThePythonExampleRuns) {
  const auto r = Run("python3 " GROP_SOURCE_DIR "/examples/exec_method.py");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = Rows();
  ASSERT_EQ(rows.size(), 6u);
  for (const auto& [id, row] : rows) {
    EXPECT_NE(row.status, Status::kError) << id << ": " << row.message;
    ASSERT_TRUE(row.R.has_value()) << id;
    EXPECT_NEAR((*row.R)(2, 2), 1.0, 1e-9);  // a rotation about the optical axis
  }
  const std::string log = ReadFile(tmp / "r.exec.log");
  EXPECT_NE(log.find("exec_method.py ready"), std::string::npos) << log;
  EXPECT_NE(log.find("started pid"), std::string::npos) << log;
  const Json prov = Json::parse(ReadFile(tmp / "r.json"));
  EXPECT_EQ(prov["method"]["options"]["cmd"],
            "python3 " GROP_SOURCE_DIR "/examples/exec_method.py");
}

// `inputs` lists files the process depends on: the provenance records each one's sha256 under
// the name it was given, and --resume refuses to continue once one holds other contents.
TEST_F(Exec, InputsAreRecordedBySha256AndResumeRefusesOtherContents) {
  const std::string model = (tmp / "model.txt").string();
  WriteFileAtomic(model, "first model");
  const std::string cmd = "python3 " GROP_SOURCE_DIR "/examples/exec_method.py";
  ASSERT_EQ(Run(cmd, {"--set", "inputs=" + model, "--limit", "2"}).exit_code, 0);
  const Json prov = Json::parse(ReadFile(tmp / "r.json"));
  EXPECT_EQ(prov["method"]["inputs"][model]["sha256"], Sha256Hex("first model"));
  const std::vector<std::string> resume = {"run",
                                           "--method",
                                           "exec",
                                           "--set",
                                           "cmd=" + cmd,
                                           "--set",
                                           "inputs=" + model,
                                           "--pairs",
                                           (tmp / "pairs.json").string(),
                                           "--out",
                                           (tmp / "r.csv").string(),
                                           "--resume"};
  WriteFileAtomic(model, "retrained model");
  const auto refused = RunGrop(resume);
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_NE(refused.err.find(Sha256Hex("first model")), std::string::npos) << refused.err;
  EXPECT_EQ(Rows().size(), 2u);
  WriteFileAtomic(model, "first model");
  const auto resumed = RunGrop(resume);
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(Rows().size(), 6u);
  // A listed file that is not there stops the run with one line naming it.
  const auto missing = Run(cmd, {"--set", "inputs=" + model + " " + (tmp / "nope.pt").string()});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("option 'inputs': no file " + (tmp / "nope.pt").string()),
            std::string::npos)
      << missing.err;
}

TEST_F(Exec, ACrashIsAnErrorRowAndThePluginIsRestarted) {
  const auto r = Run(Plugin("crash", 3));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectErrorsEvery(3, "exited with status 3 without answering");
  const std::string log = ReadFile(tmp / "r.exec.log");
  EXPECT_NE(log.find("crashing on p00003"), std::string::npos) << log;
  EXPECT_NE(log.find("restarting"), std::string::npos) << log;
}

TEST_F(Exec, AHangIsKilledAtTheTimeLimit) {
  // Python's start is not charged to the pairs (the ready line), so the limit can be tight.
  const auto r = Run(Plugin("hang", 4), {"--time-limit", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectErrorsEvery(4, "no answer within the time limit of 1 s; killed");
}

TEST_F(Exec, GarbageOutputIsAnErrorRowNamingTheProblem) {
  ASSERT_EQ(Run(Plugin("garbage", 2)).exit_code, 0);
  ExpectErrorsEvery(2, "malformed answer: not JSON: \"this is not json\"");
  ASSERT_EQ(Run(Plugin("debug", 5)).exit_code, 0);  // a stray line before the answer
  ExpectErrorsEvery(5, "not JSON: \"debug: working\"");
}

TEST_F(Exec, AWrongRIsAnErrorRowNamingTheField) {
  ASSERT_EQ(Run(Plugin("short", 1)).exit_code, 0);
  ExpectErrorsEvery(1, "R has 6 entries, expected 9");
  ASSERT_EQ(Run(Plugin("badstatus", 2)).exit_code, 0);
  ExpectErrorsEvery(2, "status \"maybe\" is not one of");
}

TEST_F(Exec, CommandsThatCannotRunStopTheRunWithOneLine) {
  auto r = Run("/no/such/program --x");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot start \"/no/such/program\""), std::string::npos) << r.err;
  r = Run("python3 'unterminated");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("unterminated single quote"), std::string::npos) << r.err;
  r = Run(Plugin("crash", 1), std::vector<std::string>{"--set", "max_consecutive_crashes=3"}, 1);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("crashed on 3 pairs in a row"), std::string::npos) << r.err;
  EXPECT_EQ(ReadResults(tmp / "r.csv").rows.size(), 2u);  // the third is left for --resume
  r = Run(Plugin("noready", 1));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("first line must be {\"ready\": true}, got \"hello\""), std::string::npos)
      << r.err;
  r = Run(Plugin("dieearly", 1));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("exited with status 4 before it was ready"), std::string::npos) << r.err;
}

TEST_F(Exec, QuotedArgumentsReachThePlugin) {
  std::filesystem::create_directories(tmp / "with space");
  std::filesystem::copy_file(GROP_SOURCE_DIR "/tests/grop/misbehaving_plugin.py",
                             tmp / "with space" / "p.py");
  const auto r = Run("python3 '" + (tmp / "with space" / "p.py").string() + "' \"short\" 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectErrorsEvery(2, "R has 6 entries");
}

// A stop request while plugins start or work (issue 17): the plugin's mode comes from a file, so
// that the --resume afterwards runs the same command (its options must match) with a plugin that
// behaves.
class ExecStop : public Exec {
 protected:
  std::string Cmd() const {
    return "python3 " GROP_SOURCE_DIR "/tests/grop/misbehaving_plugin.py @" +
           (tmp / "mode.txt").string();
  }
  std::vector<std::string> Args(int threads) const {
    return {"run",
            "--method",
            "exec",
            "--set",
            "cmd=" + Cmd(),
            "--pairs",
            (tmp / "pairs.json").string(),
            "--out",
            (tmp / "r.csv").string(),
            "--threads",
            std::to_string(threads),
            "--quiet"};
  }
  // Sends `sig` to a run `settle_ms` after `ready()` holds; returns the exit code and sets
  // `stop_s` to the time from the signal to the exit (the run is killed after 20 s: -1). Reaching
  // the stage may take long on a loaded machine (LibTorch's load, python's start: over 20 s once
  // with the suite beside two builds and a training), so that wait allows a minute.
  template <typename Ready>
  int SignalWhen(int threads, int sig, Ready ready, int settle_ms, double* stop_s) {
    const int pid = SpawnGrop(Args(threads), tmp / "o.txt", tmp / "e.txt");
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (!ready() && Clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    EXPECT_TRUE(ready()) << "the run never reached the stage to interrupt";
    std::this_thread::sleep_for(std::chrono::milliseconds(settle_ms));
    const auto t0 = Clock::now();
    ::kill(pid, sig);
    const int code = WaitForAtMost(pid, 20);
    *stop_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return code;
  }
  // The plugin pids that grop's log says it started.
  std::vector<int> StartedPids() const {
    std::vector<int> pids;
    const std::string log = ReadFile(tmp / "r.exec.log");
    static const std::regex re("started pid ([0-9]+)");
    for (std::sregex_iterator it(log.begin(), log.end(), re), end; it != end; ++it)
      pids.push_back(std::stoi((*it)[1]));
    return pids;
  }
  // After the stop: exit 130, the rows, provenance "interrupted", every plugin gone; then a
  // --resume with a plugin that behaves completes the list and keeps the rows already there.
  // `rows` < 0: any number of rows below the list's.
  void ExpectCleanStopThenResume(int code, double stop_s, int rows) {
    EXPECT_EQ(code, 130) << ReadFile(tmp / "e.txt");
    EXPECT_LT(stop_s, 3.0);  // not startup_timeout_s (600 s) nor the pair's wait (forever)
    EXPECT_NE(ReadFile(tmp / "e.txt").find("--resume"), std::string::npos);
    const ResultsFile before = ReadResults(tmp / "r.csv");
    if (rows >= 0)
      EXPECT_EQ(before.rows.size(), static_cast<size_t>(rows));
    else
      EXPECT_LT(before.rows.size(), pairs);
    EXPECT_EQ(before.truncated_tail_bytes, 0u);
    EXPECT_EQ(Json::parse(ReadFile(tmp / "r.json"))["status"], "interrupted");
    const std::vector<int> pids = StartedPids();
    EXPECT_FALSE(pids.empty());
    for (int pid : pids) EXPECT_FALSE(ProcessExists(pid)) << "plugin pid " << pid << " left";

    WriteText(tmp / "mode.txt", "ok");
    std::vector<std::string> resume = Args(2);
    resume.push_back("--resume");
    const auto r = RunGrop(resume);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto after = Rows();
    ASSERT_EQ(after.size(), pairs);
    for (const ResultRow& row : before.rows)
      EXPECT_EQ(FormatResultRow(after.at(row.pair_id)), FormatResultRow(row)) << row.pair_id;
    EXPECT_EQ(Json::parse(ReadFile(tmp / "r.json"))["status"], "complete");
  }
  size_t pairs = 6;  // in the list (Exec::SetUp)
};

// The known bug: a plugin that never prints its ready line kept grop waiting for
// startup_timeout_s after SIGTERM. Now the wait wakes at once, the plugin is killed and reaped,
// and no second worker's plugin is started.
TEST_F(ExecStop, SigtermWhileThePluginStartsStopsAtOnce) {
  WriteText(tmp / "mode.txt", "slowready");
  double stop_s = 0;
  const int code = SignalWhen(
      2, SIGTERM, [&] { return WaitForText(tmp / "r.exec.log", "started in mode slowready", 0); },
      100, &stop_s);
  EXPECT_EQ(StartedPids().size(), 1u);
  EXPECT_NE(ReadFile(tmp / "r.exec.log").find("before it was ready"), std::string::npos);
  ExpectCleanStopThenResume(code, stop_s, 0);
}

// Two workers each wait for an answer that never comes (no time limit): SIGINT reaches one
// thread, both waits wake (the stop pipe), both plugins are killed, the finished rows stay and
// the two pairs in flight get no row.
TEST_F(ExecStop, SigintWhileWaitingForAnswersStopsAtOnce) {
  WriteText(tmp / "mode.txt", "hangfrom 3");
  double stop_s = 0;
  // Pairs are taken in list order: once p00000-p00002 have rows, the workers soon wait on p00003
  // and p00004.
  const int code = SignalWhen(
      2, SIGINT, [&] { return CompleteRows(tmp / "r.csv") == 3; }, 300, &stop_s);
  const std::string log = ReadFile(tmp / "r.exec.log");
  EXPECT_NE(log.find("during pair p00003"), std::string::npos) << log;
  EXPECT_NE(log.find("during pair p00004"), std::string::npos) << log;
  ExpectCleanStopThenResume(code, stop_s, 3);
}

// A plugin that answers without reading its requests: grop's writes fill the plugin's stdin pipe
// and the next one blocks. SIGTERM then stops at once (the write waits in poll() beside the stop
// pipe, as the answer's read does), the plugin is killed and the pair being sent gets no row.
TEST_F(ExecStop, SigtermWhileARequestCannotBeSentStopsAtOnce) {
  pairs = 40;
  WriteRunnablePairList(tmp.path(), static_cast<int>(pairs));
  WriteText(tmp / "mode.txt", "deaf 40");
  double stop_s = 0;
  // Requests of a few hundred bytes: a one-page pipe holds about ten; then the write blocks.
  const int code = SignalWhen(
      1, SIGTERM, [&] { return CompleteRows(tmp / "r.csv") >= 3; }, 1000, &stop_s);
  const std::string log = ReadFile(tmp / "r.exec.log");
  EXPECT_NE(log.find("while sending pair"), std::string::npos) << log;
  ExpectCleanStopThenResume(code, stop_s, -1);
}

}  // namespace
}  // namespace grop
