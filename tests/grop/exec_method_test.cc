// The `exec` method: command splitting, and grop run with Python plugins that behave (the example
// in examples/) and that crash, hang, print garbage or answer a wrong R.
#include "grop/exec_method.h"

#include <gtest/gtest.h>

#include <map>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/results.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::RunGrop;
using testing::TempDir;
using testing::WriteRunnablePairList;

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

}  // namespace
}  // namespace grop
