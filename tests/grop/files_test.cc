// One writer per output (grop/files.h, OutputLock): a second writer is refused naming the holder,
// a released or killed holder's lock blocks nobody, and outputs of other names do not interact.
#include "grop/files.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>

#include "grop/error.h"
#include "test_util.h"

namespace grop {
namespace {

using testing::TempDir;

std::string RefusalOf(const std::filesystem::path& output) {
  try {
    OutputLock::Acquire(output);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(OutputLock, ASecondWriterIsRefusedNamingTheOutputAndTheHolder) {
  TempDir tmp;
  const auto out = tmp / "r.csv";
  const OutputLock held = OutputLock::Acquire(out);
  const std::string e = RefusalOf(out);
  EXPECT_NE(e.find(out.string() + ": another process is writing it (pid " +
                   std::to_string(::getpid()) + ", host "),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("wait for it to finish or stop it"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  // Another output beside it (another shard's file) is free.
  EXPECT_NO_THROW(OutputLock::Acquire(tmp / "r.shard1.csv"));
}

TEST(OutputLock, ReleaseRemovesTheLockFileAndFreesTheOutput) {
  TempDir tmp;
  const auto out = tmp / "sweep";
  { const OutputLock held = OutputLock::Acquire(out / ""); }  // a folder, trailing slash
  EXPECT_FALSE(std::filesystem::exists(tmp / "sweep.lock"));
  OutputLock again = OutputLock::Acquire(out);
  EXPECT_TRUE(std::filesystem::exists(tmp / "sweep.lock"));
  const OutputLock moved = std::move(again);
  EXPECT_NE(RefusalOf(out), "");  // the moved-to lock still holds it
}

TEST(OutputLock, AHolderKilledWithSigkillDoesNotBlockTheNextWriter) {
  TempDir tmp;
  const auto out = tmp / "r.csv";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(ready[0]);
    const OutputLock held = OutputLock::Acquire(out);
    const char c = 1;
    if (::write(ready[1], &c, 1) != 1) ::_exit(1);
    for (;;) ::pause();
  }
  ::close(ready[1]);
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ::close(ready[0]);
  const std::string refused = RefusalOf(out);
  EXPECT_NE(refused.find("(pid " + std::to_string(child) + ", "), std::string::npos) << refused;
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(std::filesystem::exists(tmp / "r.csv.lock"));  // left behind, stale
  EXPECT_NO_THROW(OutputLock::Acquire(out));
}

}  // namespace
}  // namespace grop
