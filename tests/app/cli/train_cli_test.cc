// `grop train` end to end: every learned method is trained through the CLI with the same
// options, its weights run through `grop run`, and bad --set values are one-line usage errors.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <sstream>
#include <thread>

#include "grop/files.h"
#include "grop/pair_list.h"
#include "grop/sha256.h"
#include "methods/ours_test_util.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::RunGrop;
namespace fs = std::filesystem;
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
    // An Objaverse-protocol list: validation turns its queries as that protocol's test lists do,
    // and the log starts with the identity's figure on the same pairs.
    EXPECT_EQ(config["data"]["val_inplane"], true);
    EXPECT_EQ(
        ReadFile(tmp / method / "train.log").rfind("validation floor: identity val_acc30 ", 0), 0u);
    // The learning curve: one row per validation, at its global step, with the floor.
    const std::string curve = ReadFile(tmp / method / "validation.csv");
    EXPECT_EQ(curve.rfind("step,val_acc30,identity_acc30\n", 0), 0u) << curve;
    EXPECT_EQ(std::count(curve.begin(), curve.end(), '\n'),
              1 + config["train"]["epochs"].get<int>())
        << curve;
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

// A folder that holds a run is continued only by --resume, and only with the options it was
// trained with (a resumed run must equal an uninterrupted one); raising --epochs continues it.
TEST_F(TrainCli, ResumeContinuesOnlyTheSameRun) {
  const std::vector<std::string> first = Train("regress", "r");
  ASSERT_EQ(RunGrop(first).exit_code, 0);
  const std::string weights = ReadFile(tmp / "r" / "weights.pt");

  const auto again = RunGrop(first);  // no --resume: the run is not overwritten
  EXPECT_EQ(again.exit_code, 2) << again.err;
  EXPECT_NE(again.err.find("--resume"), std::string::npos) << again.err;
  EXPECT_EQ(ReadFile(tmp / "r" / "weights.pt"), weights);

  std::vector<std::string> other = first;
  other.insert(other.end(), {"--resume", "--lr", "0.5", "--set", "hidden=64"});
  const auto r = RunGrop(other);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("train/lr: checkpoint 0.0001, now 0.5"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("model/net/hidden:"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile(tmp / "r" / "weights.pt"), weights);

  std::vector<std::string> longer = first;
  for (size_t i = 0; i + 1 < longer.size(); ++i) {
    if (longer[i] == "--epochs") longer[i + 1] = "2";
    if (longer[i] == "--threads") longer[i + 1] = "2";  // threads may differ
  }
  // --keep-epochs is output only: a run made without it resumes with it.
  longer.insert(longer.end(), {"--resume", "--keep-epochs"});
  const auto l = RunGrop(longer);
  ASSERT_EQ(l.exit_code, 0) << l.err;
  // Each epoch run with --keep-epochs leaves its weights, which `grop run` takes; when that
  // epoch is the best, they answer as weights.pt does (the files differ in the archive's folder
  // name, which LibTorch takes from the file's).
  EXPECT_FALSE(fs::exists(tmp / "r" / "epoch-1.pt"));
  ASSERT_TRUE(fs::exists(tmp / "r" / "epoch-2.pt"));
  const auto answers = [&](const std::string& w) {
    const fs::path csv = tmp / (w + ".csv");
    const auto run = RunGrop({"run", "--method", "regress", "--pairs",
                              (tmp / "data" / "list.json").string(), "--out", csv.string(),
                              "--limit", "2", "--set", "weights=" + (tmp / "r" / w).string()});
    EXPECT_EQ(run.exit_code, 0) << run.err;
    std::istringstream in(ReadFile(csv));
    std::string rows, line;
    while (std::getline(in, line))  // pair_id and R, not the time
      rows += line.substr(0, line.find(',', line.find(',') + 1)) + "\n";
    return rows;
  };
  const std::string log = ReadFile(tmp / "r" / "train.log");
  const size_t e2 = log.find("epoch 2 val_acc30");
  ASSERT_NE(e2, std::string::npos) << log;
  const std::string epoch2 = answers("epoch-2.pt");
  if (log.substr(e2, log.find('\n', e2) - e2).find("(best)") != std::string::npos)
    EXPECT_EQ(epoch2, answers("weights.pt"));
  else
    EXPECT_EQ(ReadFile(tmp / "r" / "weights.pt"), weights);
  EXPECT_EQ(log.find("epoch 1 val_acc30"), log.rfind("epoch 1 val_acc30")) << log;
  EXPECT_NE(l.err.find("2 epochs instead of 1"), std::string::npos) << l.err;

  // A truncated checkpoint is named, not a LibTorch trace.
  const std::string ckpt = ReadFile(tmp / "r" / "checkpoint.pt");
  WriteFileAtomic(tmp / "r" / "checkpoint.pt", ckpt.substr(0, ckpt.size() / 2));
  const auto t = RunGrop(longer);
  EXPECT_EQ(t.exit_code, 1) << t.err;
  EXPECT_NE(t.err.find("checkpoint.pt: not a complete training checkpoint"), std::string::npos)
      << t.err;
}

// --init starts a run from another run's weights (a curriculum's stage) and records them with
// their sha256; weights of another configuration are a usage error naming the file.
TEST_F(TrainCli, InitStartsFromAnotherRunsWeightsAndRecordsThem) {
  ASSERT_EQ(RunGrop(Train("regress", "stage1")).exit_code, 0);
  const fs::path w = tmp / "stage1" / "weights.pt";
  std::vector<std::string> second = Train("regress", "stage2");
  second.insert(second.end(), {"--init", w.string()});
  const auto r = RunGrop(second);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json config = Json::parse(ReadFile(tmp / "stage2" / "config.json"));
  EXPECT_EQ(config.at("data").at("init").at("sha256"), Sha256Hex(ReadFile(w)));

  std::vector<std::string> other = Train("regress", "stage3");
  other.insert(other.end(), {"--set", "hidden=64", "--init", w.string()});
  const auto bad = RunGrop(other);
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("--init " + w.string()), std::string::npos) << bad.err;
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  EXPECT_FALSE(fs::exists(tmp / "stage3" / "checkpoint.pt"));
}

// SIGTERM in the middle of an epoch (issue 17): exit 130, the epoch in progress is given up, so
// checkpoint.pt and weights.pt stay those of the last whole epoch; --resume continues from there
// and each epoch is validated once.
TEST_F(TrainCli, SigtermMidEpochKeepsTheLastWholeEpochAndResumeContinues) {
  std::vector<std::string> args = Train("regress", "t");
  for (size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--epochs") args[i + 1] = "2";
    if (args[i] == "--steps-per-epoch") args[i + 1] = "100";  // a log line every 20 steps
  }
  const auto out = tmp / "t";
  const int pid = testing::SpawnGrop(args, tmp / "o.txt", tmp / "e.txt");
  // Epoch 1 is checkpointed once epoch 2 has logged its 20th step.
  const bool mid = testing::WaitForText(out / "train.log", "epoch 2 step 20/100", 60);
  const std::string ckpt = ReadFile(out / "checkpoint.pt"), weights = ReadFile(out / "weights.pt");
  ::kill(pid, SIGTERM);
  const int code = testing::WaitForAtMost(pid, 30);
  ASSERT_TRUE(mid) << ReadFile(tmp / "e.txt");
  EXPECT_EQ(code, 130) << ReadFile(tmp / "e.txt");
  EXPECT_NE(ReadFile(tmp / "e.txt").find("--resume"), std::string::npos);
  EXPECT_EQ(ReadFile(out / "checkpoint.pt"), ckpt);  // not a half epoch
  EXPECT_EQ(ReadFile(out / "weights.pt"), weights);
  std::string log = ReadFile(out / "train.log");
  EXPECT_NE(log.find("interrupted in epoch 2"), std::string::npos) << log;
  EXPECT_EQ(log.find("epoch 2 val_acc30"), std::string::npos) << log;

  args.push_back("--resume");
  const auto r = RunGrop(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  log = ReadFile(out / "train.log");
  for (const char* line : {"epoch 1 val_acc30", "epoch 2 val_acc30"}) {
    EXPECT_NE(log.find(line), std::string::npos) << line << "\n" << log;
    EXPECT_EQ(log.find(line), log.rfind(line)) << line << "\n" << log;
  }
  EXPECT_NE(ReadFile(out / "checkpoint.pt"), ckpt);
}

// One training per folder (issue 47): while one `grop train` writes a folder, a second one into
// it, with --resume or without, stops at once with one line naming the folder and the holder's
// pid, and the first goes on (here until its SIGTERM).
TEST_F(TrainCli, ASecondTrainingIntoTheSameFolderIsRefusedWhileOneRuns) {
  std::vector<std::string> args = Train("regress", "t");
  for (size_t i = 0; i + 1 < args.size(); ++i)  // far longer than the test: stopped by SIGTERM
    if (args[i] == "--steps-per-epoch") args[i + 1] = "1000000";
  const auto out = tmp / "t";
  const int pid = testing::SpawnGrop(args, tmp / "o.txt", tmp / "e.txt");
  const bool running = testing::WaitForText(out / "train.log", "epoch 1 step 20/1000000", 60);
  std::vector<testing::ProcessResult> second;
  for (bool resume : {false, true}) {
    std::vector<std::string> a = args;
    if (resume) a.push_back("--resume");
    second.push_back(RunGrop(a));
  }
  ::kill(pid, SIGTERM);
  const int code = testing::WaitForAtMost(pid, 30);
  ASSERT_TRUE(running) << ReadFile(tmp / "e.txt");
  for (const auto& r : second) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(out.string() + ": another process is writing it (pid " +
                         std::to_string(pid) + ", "),
              std::string::npos)
        << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
  }
  EXPECT_EQ(code, 130) << ReadFile(tmp / "e.txt");
  EXPECT_FALSE(fs::exists(tmp / "t.lock"));  // released by the first, which stopped cleanly
}

TEST_F(TrainCli, BadSettingsAreOneLineUsageErrors) {
  struct Case {
    std::string method, set, says;
  };
  for (const Case& c :
       std::vector<Case>{{"relpose", "nope=1", "no option \"nope\""},
                         {"regress", "hidden=abc", "bad value for net.hidden"},
                         {"ours", "attention=maybe", "bad value for net.attention"},
                         {"ours", "dim=100", "dim must equal c3d * feature_size"},
                         // relpose: `encoder` is net.encoder (the shallowest), so its backbone's
                         // is reached by its dotted path.
                         {"relpose", "encoder=midas", "encoder must be cnn, ours or xfeat"},
                         {"relpose", "backbone.encoder=midas", "encoder must be cnn or xfeat"},
                         {"ours", "encoder=xfeat", "enc_channels must be 64"}}) {
    std::vector<std::string> args = Train(c.method, "bad");
    args.insert(args.end(), {"--set", c.set});
    const auto r = RunGrop(args);
    EXPECT_EQ(r.exit_code, 2) << c.set << ": " << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
  // CUDA: this build's LibTorch has none (or GROP's loop is CPU-only): a clear refusal.
  std::vector<std::string> cuda = Train("regress", "cuda");
  cuda.insert(cuda.end(), {"--device", "cuda"});
  const auto g = RunGrop(cuda);
  EXPECT_EQ(g.exit_code, 2) << g.err;
  EXPECT_NE(g.err.find("--device cuda: "), std::string::npos) << g.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "cuda"));
  const auto r = RunGrop({"train", "--method", "identity", "--pairs",
                          (tmp / "data" / "list.json").string(), "--out", (tmp / "x").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace grop
