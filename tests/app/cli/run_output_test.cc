// `grop run` when its results folder fills up or is read-only (issue 17): the run stops with one
// line naming the file (exit 1), the rows written before stay whole, and --resume afterwards
// loses none of them.
//
// The full disk is a small tmpfs mounted on the results folder, so that test needs root (and a
// kernel that lets it mount: not every container does); it skips with the reason otherwise. The
// read-only folder is a read-only remount of such a tmpfs as root, and chmod elsewhere (root
// ignores permission bits).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <thread>

#include "grop/files.h"
#include "grop/results.h"
#include "run_fixture.h"
#include "test_util.h"

namespace grop {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::CompleteRows;
using testing::RunGrop;
using testing::SpawnGrop;
using testing::TempDir;
using testing::WaitForAtMost;
using testing::WriteRunnablePairList;

class RunOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteRunnablePairList(tmp.path(), kPairs);
    fs::create_directories(dir);
  }
  void TearDown() override {
    if (mounted) ::umount2(dir.c_str(), MNT_DETACH);
    std::error_code ec;  // so that TempDir can remove what chmod protected
    fs::permissions(dir, fs::perms::owner_all, ec);
    fs::permissions(dir / "r.csv", fs::perms::owner_read | fs::perms::owner_write, ec);
  }
  // Mounts a tmpfs of `size` ("64k") on the results folder; "" when it did, else why not.
  std::string MountTmpfs(const std::string& size) {
    if (::geteuid() != 0) return "needs root to mount a tmpfs";
    if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, ("size=" + size).c_str()) != 0)
      return std::string("cannot mount a tmpfs here: ") + std::strerror(errno);
    mounted = true;
    return "";
  }
  // Makes the results folder and file read-only (true) or writable again (false).
  void ReadOnly(bool on) {
    if (mounted) {
      ASSERT_EQ(::mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT | (on ? MS_RDONLY : 0), nullptr),
                0)
          << std::strerror(errno);
      return;
    }
    const auto file = on ? fs::perms::owner_read : fs::perms::owner_read | fs::perms::owner_write;
    fs::permissions(dir / "r.csv", file);
    fs::permissions(dir, on ? fs::perms::owner_read | fs::perms::owner_exec : fs::perms::owner_all);
  }
  std::vector<std::string> Run(std::vector<std::string> extra = {}) const {
    std::vector<std::string> a = {"run",
                                  "--method",
                                  "random",
                                  "--set",
                                  "delay_ms=" + std::to_string(delay_ms),
                                  "--pairs",
                                  (tmp / "pairs.json").string(),
                                  "--out",
                                  (dir / "r.csv").string(),
                                  "--threads",
                                  "1",
                                  "--quiet"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  // --resume completes the list, and every row of `before` is still there, byte for byte.
  void ExpectResumeKeeps(const ResultsFile& before) {
    const auto r = RunGrop(Run({"--resume"}));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const ResultsFile after = ReadResults(dir / "r.csv");
    ASSERT_EQ(after.rows.size(), static_cast<size_t>(kPairs));
    EXPECT_EQ(after.truncated_tail_bytes, 0u);
    std::map<std::string, std::string> lines;
    for (const ResultRow& row : after.rows) lines[row.pair_id] = FormatResultRow(row);
    for (const ResultRow& row : before.rows)
      EXPECT_EQ(lines[row.pair_id], FormatResultRow(row)) << row.pair_id;
    EXPECT_EQ(Json::parse(ReadFile(dir / "r.json"))["status"], "complete");
  }
  static constexpr int kPairs = 40;  // about 230 bytes a row: more than a 4 KiB page
  int delay_ms = 0;                  // per pair (method `random`)
  TempDir tmp;
  const fs::path dir = tmp / "out";
  bool mounted = false;
};

// The disk fills up while rows are being written: one line naming the results file, exit 1;
// once there is room again, --resume cuts off the torn last row and keeps every whole one.
TEST_F(RunOutput, DiskFullStopsWithOneLineAndResumeLosesNoRow) {
  if (const std::string why = MountTmpfs("64k"); !why.empty()) GTEST_SKIP() << why;
  delay_ms = 10;  // slow enough to fill the disk while it runs
  const int pid = SpawnGrop(Run(), tmp / "o.txt", tmp / "e.txt");
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (CompleteRows(dir / "r.csv") < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(2ms);
  // Fill every free page: the results file can still grow to the end of its last page (a row or
  // a dozen), then a write fails part-way.
  {
    const int fd = ::open((dir / "filler").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    const std::string block(4096, 'x');
    while (::write(fd, block.data(), block.size()) > 0) {
    }
    EXPECT_EQ(errno, ENOSPC);
    ::close(fd);
  }
  const int code = WaitForAtMost(pid, 30);
  const std::string err = ReadFile(tmp / "e.txt");
  EXPECT_EQ(code, 1) << err;
  EXPECT_EQ(testing::CountLines(err), 1) << err;
  EXPECT_EQ(err.rfind("grop: error: " + (dir / "r.csv").string() + ": write failed: No space", 0),
            0u)
      << err;
  EXPECT_NE(err.find("--resume"), std::string::npos) << err;
  const ResultsFile before = ReadResults(dir / "r.csv");
  EXPECT_GE(before.rows.size(), 3u);
  EXPECT_LT(before.rows.size(), static_cast<size_t>(kPairs));

  // Still full: --resume cuts off the torn row, then cannot write the provenance; one line naming
  // it, and no whole row lost.
  auto again = RunGrop(Run({"--resume"}));
  EXPECT_EQ(again.exit_code, 1) << again.err;
  EXPECT_EQ(testing::CountLines(again.err), 1) << again.err;
  EXPECT_NE(again.err.find((dir / "r.json").string() + ": write failed: No space"),
            std::string::npos)
      << again.err;
  EXPECT_EQ(ReadResults(dir / "r.csv").rows.size(), before.rows.size());

  fs::remove(dir / "filler");
  ExpectResumeKeeps(before);
}

// A results folder that is read-only when a run is resumed: one line naming the file, exit 1,
// nothing changed (also when the file ends in a torn row that --resume would cut off); writable
// again, --resume finishes.
TEST_F(RunOutput, ReadOnlyResultsFolderStopsWithOneLineAndResumeLosesNoRow) {
  if (::geteuid() == 0) {
    if (const std::string why = MountTmpfs("1m"); !why.empty())
      GTEST_SKIP() << "root ignores chmod, and " << why;
  }
  ASSERT_EQ(RunGrop(Run({"--limit", "5"})).exit_code, 0);
  const std::string csv = ReadFile(dir / "r.csv"), prov = ReadFile(dir / "r.json");
  const ResultsFile before = ReadResults(dir / "r.csv");
  ASSERT_EQ(before.rows.size(), 5u);

  ReadOnly(true);
  auto r = RunGrop(Run({"--resume"}));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("grop: error: " + (dir / "r.csv").string() + ": cannot open", 0), 0u)
      << r.err;
  EXPECT_EQ(ReadFile(dir / "r.csv"), csv);
  EXPECT_EQ(ReadFile(dir / "r.json"), prov);

  // A torn last row (what a full disk leaves) cannot be cut off either: said so, nothing changed.
  ReadOnly(false);
  {
    std::ofstream out(dir / "r.csv", std::ios::app | std::ios::binary);
    out << "p00029,0.5 0.5";
  }
  const std::string torn = ReadFile(dir / "r.csv");
  ReadOnly(true);
  r = RunGrop(Run({"--resume"}));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find((dir / "r.csv").string() + ": cannot cut off its incomplete last line"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(ReadFile(dir / "r.csv"), torn);

  ReadOnly(false);
  ExpectResumeKeeps(before);
}

}  // namespace
}  // namespace grop
