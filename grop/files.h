// Whole-file I/O with atomic replacement.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace grop {

// Reads the whole file; throws IoError naming the file when it cannot.
std::string ReadFile(const std::filesystem::path& path);

// Writes `content` to a temporary file beside `path`, fsyncs it and renames it over `path`, so a
// killed process leaves either the old file or the new one, never a torn one. Creates missing
// parent folders. Throws IoError naming the file.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view content);

// One writer per output: an exclusive advisory lock on an output (a results file, a folder) held
// for as long as this process writes it, so that a second `grop run --resume` of the same file,
// a sweep started twice or a second training into one folder stops at once instead of writing
// rows twice. The lock is flock(2) on the file `OUTPUT.lock` beside the output, which records the
// holder (pid, host, start time, command line) for the refusal's message and is removed on
// release. The kernel drops the lock with the holder's last descriptor, so a holder killed by
// SIGKILL leaves at most a stale `.lock` file, which does not block the next process. Outputs of
// different names (the shards of one list, each in its own file) do not interact.
class OutputLock {
 public:
  // Takes the lock, creating the output's parent folder if needed. Throws UsageError when another
  // process holds it: "OUTPUT: another process is writing it (pid ..., host ..., since ...:
  // COMMAND); wait for it to finish or stop it", and IoError when the lock file cannot be made
  // for another reason than a folder where no file can be made (read-only, no permission); in
  // such a folder the existing output itself is locked, or nothing when there is none, and the
  // command's own write then fails with its own message.
  static OutputLock Acquire(const std::filesystem::path& output);

  OutputLock(OutputLock&& other) noexcept;
  OutputLock& operator=(OutputLock&&) = delete;
  OutputLock(const OutputLock&) = delete;
  ~OutputLock();

  // The lock file: `output` with ".lock" appended (a trailing slash of a folder dropped first).
  static std::filesystem::path LockPath(const std::filesystem::path& output);

 private:
  OutputLock(int fd, std::filesystem::path lock_path) : fd_(fd), lock_path_(std::move(lock_path)) {}
  int fd_ = -1;
  std::filesystem::path lock_path_;
};

}  // namespace grop
