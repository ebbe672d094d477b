// `grop train` end to end: every learned method is trained through the CLI with the same
// options, its weights run through `grop run`, and bad --set values are one-line usage errors.
#include <gtest/gtest.h>

#include "grop/files.h"
#include "grop/pair_list.h"
#include "methods/ours_test_util.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::RunGrop;
using testing::TempDir;

int Lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

class TrainCli : public ::testing::Test {
 protected:
  void SetUp() override {
    PairList list = testing::BoxPairs(tmp / "data", 3);
    WritePairList(tmp / "data" / "list.json", list);
    sha256 = list.sha256;
  }
  std::vector<std::string> Train(const std::string& method, const std::string& out) const {
    return {"train",
            "--method",
            method,
            "--pairs",
            (tmp / "data" / "list.json").string(),
            "--out",
            (tmp / out).string(),
            "--epochs",
            "1",
            "--steps-per-epoch",
            "2",
            "--batch",
            "2",
            "--val-pairs",
            "2",
            "--val-objects",
            "1",
            "--threads",
            "1",
            "--set",
            "input_size=32",
            "--set",
            "enc_channels=32"};
  }
  TempDir tmp;
  std::string sha256;
};

TEST_F(TrainCli, EveryLearnedMethodTrainsAndItsWeightsRun) {
  for (const std::string method : {"ours", "relpose", "regress"}) {
    std::vector<std::string> args = Train(method, method);
    if (method == "ours")
      for (const char* kv : {"train_hypotheses=16", "val_hypotheses=16", "blocks=1"})
        args.insert(args.end(), {"--set", kv});
    if (method == "relpose")
      for (const char* kv : {"train_queries=64", "val_rotations=64"})
        args.insert(args.end(), {"--set", kv});
    const auto t = RunGrop(args);
    ASSERT_EQ(t.exit_code, 0) << method << ": " << t.err;
    for (const char* f : {"weights.pt", "config.json", "train.log", "checkpoint.pt"})
      EXPECT_TRUE(std::filesystem::exists(tmp / method / f)) << method << " " << f;
    // config.json says what the weights are and where their data came from.
    const Json config = Json::parse(ReadFile(tmp / method / "config.json"));
    EXPECT_EQ(config["model"]["method"], method);
    EXPECT_EQ(config["data"]["sha256"], sha256);
    EXPECT_EQ(config["data"]["val_objects"], 1);
    std::vector<std::string> run = {"run",
                                    "--method",
                                    method,
                                    "--pairs",
                                    (tmp / "data" / "list.json").string(),
                                    "--out",
                                    (tmp / (method + ".csv")).string(),
                                    "--limit",
                                    "2",
                                    "--set",
                                    "weights=" + (tmp / method / "weights.pt").string()};
    if (method == "ours") run.insert(run.end(), {"--set", "hypotheses=200"});
    if (method == "relpose") run.insert(run.end(), {"--set", "rotations=200"});
    const auto r = RunGrop(run);
    ASSERT_EQ(r.exit_code, 0) << method << ": " << r.err;
    EXPECT_EQ(Lines(ReadFile(tmp / (method + ".csv"))), 3) << method;  // header + 2 rows
  }
}

TEST_F(TrainCli, BadSettingsAreOneLineUsageErrors) {
  struct Case {
    std::string method, set, says;
  };
  for (const Case& c :
       std::vector<Case>{{"relpose", "nope=1", "no option \"nope\""},
                         {"regress", "hidden=abc", "bad value for net.hidden"},
                         {"ours", "attention=maybe", "bad value for net.attention"},
                         {"ours", "dim=100", "dim must equal c3d * feature_size"}}) {
    std::vector<std::string> args = Train(c.method, "bad");
    args.insert(args.end(), {"--set", c.set});
    const auto r = RunGrop(args);
    EXPECT_EQ(r.exit_code, 2) << c.set << ": " << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
  const auto r = RunGrop({"train", "--method", "identity", "--pairs",
                          (tmp / "data" / "list.json").string(), "--out", (tmp / "x").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace grop
