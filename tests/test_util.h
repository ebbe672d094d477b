// Helpers shared by GROP's tests: temporary folders, running the `grop` binary, synthetic lists.
#pragma once

#include <algorithm>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "grop/pair_list.h"

namespace grop::testing {

// The number of '\n' in `s`: lines of a results file or of a program's output.
inline int CountLines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

// The message of `Config::FromJson(j)`'s std::invalid_argument (empty when `j` reads): the learned
// methods' configuration tests compare it with the exact line a user would see.
template <typename Config, typename Json>
std::string FromJsonErrorOf(const Json& j) {
  try {
    (void)Config::FromJson(j);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// A fresh empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct ProcessResult {
  int exit_code = -1;
  std::string out, err;
};
// Runs the built `grop` binary with `args` (no shell), capturing stdout and stderr.
ProcessResult RunGrop(const std::vector<std::string>& args);
// Starts the `grop` binary with `args` without waiting (stdin /dev/null, stdout and stderr to
// the given files); returns its pid.
int SpawnGrop(const std::vector<std::string>& args, const std::filesystem::path& out,
              const std::filesystem::path& err);
// Waits for a spawned process; its exit code, or 128 + signal.
int WaitFor(int pid);
// Like WaitFor, but for at most `timeout_s` seconds: a process still running then is killed
// (SIGKILL), reaped, and -1 returned, so that a test of a stop that does not work fails instead
// of hanging.
int WaitForAtMost(int pid, double timeout_s);
// Waits up to `timeout_s` seconds for `file` to exist and contain `text`; whether it did.
bool WaitForText(const std::filesystem::path& file, const std::string& text, double timeout_s);
// Whether a process with this pid exists (kill(pid, 0)); a child that was reaped does not.
bool ProcessExists(int pid);

// ../shared/data, or empty when absent (tests then GTEST_SKIP with a message).
std::filesystem::path SharedDataDir();

// In a test of the `grop` program or the method registry that runs a LibTorch method (ours,
// relpose, regress, xfeat-lg, xfeat-dense) or `grop train`: skips it in a build whose `grop` and
// registry have neither (GROP_WITH_TORCH=OFF or GROP_CLI_WITH_TORCH=OFF, as in the clang
// sanitizer stage; CMakeLists.txt).
#define GROP_SKIP_WITHOUT_TORCH()                                                    \
  do {                                                                               \
    if (!GROP_TORCH_METHODS)                                                         \
      GTEST_SKIP() << "grop and the method registry are built without the LibTorch " \
                      "methods (GROP_WITH_TORCH or GROP_CLI_WITH_TORCH is OFF)";     \
  } while (0)

// A valid pair list with n pairs over the given objects: random view rotations from `seed`,
// K of a 640x480 camera, boxes inside the image.
PairList MakeSyntheticPairList(int n, const std::vector<std::string>& objects, uint64_t seed,
                               Averaging averaging = Averaging::kPooled);

void WriteText(const std::filesystem::path& path, const std::string& text);

// Every regular file below `dir` (recursively) by its path relative to `dir`, with its bytes:
// for "byte-identical output" checks.
std::map<std::string, std::string> ReadTree(const std::filesystem::path& dir);

}  // namespace grop::testing
