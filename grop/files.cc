#include "grop/files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "grop/error.h"
#include "grop/results.h"

namespace grop {

std::string ReadFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw IoError(path.string() + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open for reading: " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw IoError(path.string() + ": read failed");
  return s.str();
}

void WriteFileAtomic(const std::filesystem::path& path, std::string_view content) {
  static std::atomic<unsigned> counter{0};
  if (path.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
    if (ec) throw IoError(path.parent_path().string() + ": cannot create folder: " + ec.message());
  }
  const std::string tmp = path.string() + ".tmp." + std::to_string(::getpid()) + "." +
                          std::to_string(counter.fetch_add(1));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(path.string() + ": cannot write: " + std::strerror(errno));
  size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      const std::string err = n < 0 ? std::strerror(errno) : "no progress";
      ::close(fd);
      ::unlink(tmp.c_str());
      throw IoError(path.string() + ": write failed: " + err);
    }
    done += static_cast<size_t>(n);
  }
  // A full disk can show only here (delayed allocation, NFS): both are checked, and the
  // descriptor is closed either way.
  const int synced = ::fsync(fd) == 0 ? 0 : errno;
  const int closed = ::close(fd) == 0 ? 0 : errno;
  if (synced != 0 || closed != 0) {
    ::unlink(tmp.c_str());
    throw IoError(path.string() + ": write failed: " + std::strerror(synced ? synced : closed));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw IoError(path.string() + ": cannot replace: " + err);
  }
}

namespace {

// This process's command line from /proc/self/cmdline, its arguments joined by spaces, made
// printable; "" where /proc is not mounted.
std::string OwnCommandLine() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!raw.empty() && raw.back() == '\0') raw.pop_back();
  for (char& c : raw)
    if (c == '\0') c = ' ';
  return Printable(raw, 300);
}

std::string HostName() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) return "unknown";
  return host;
}

}  // namespace

std::filesystem::path OutputLock::LockPath(const std::filesystem::path& output) {
  std::string s = output.string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s + ".lock";
}

OutputLock OutputLock::Acquire(const std::filesystem::path& output) {
  const std::filesystem::path lock_path = LockPath(output);
  if (lock_path.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(lock_path.parent_path(), ec);
    if (ec)
      throw IoError(lock_path.parent_path().string() + ": cannot create folder: " + ec.message());
  }
  // The holder removes the lock file on release; a process that opened it just before then holds
  // a lock on a file no longer at the path, so the lock counts only when the path still names
  // the locked file (the usual check for flock on a removable file). Otherwise it tries again.
  for (int attempt = 0;; ++attempt) {
    int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0 && (errno == EROFS || errno == EACCES || errno == EPERM)) {
      // A folder where no file can be made (read-only, no permission): the output cannot be made
      // there either, only an existing file appended to, so the output itself is locked when it
      // exists (no holder record then), and the command goes on to its own, more precise error.
      fd = ::open(output.c_str(), O_RDONLY | O_CLOEXEC);
      if (fd < 0) return OutputLock(-1, {});
      if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        ::close(fd);
        throw UsageError(output.string() +
                         ": another process is writing it; wait for it to finish or stop it");
      }
      return OutputLock(fd, {});
    }
    if (fd < 0)
      throw IoError(lock_path.string() +
                    ": cannot create the output's lock file: " + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      std::string holder;
      if (err == EWOULDBLOCK) {
        char buf[1024];
        const ssize_t n = ::pread(fd, buf, sizeof buf, 0);
        if (n > 0) holder = std::string(buf, static_cast<size_t>(n));
        while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' '))
          holder.pop_back();
      }
      ::close(fd);
      if (err != EWOULDBLOCK)
        throw IoError(lock_path.string() + ": cannot lock: " + std::strerror(err));
      throw UsageError(output.string() + ": another process is writing it (" +
                       (holder.empty() ? std::string("its details are not recorded yet")
                                       : Printable(holder, 600)) +
                       "); wait for it to finish or stop it");
    }
    struct stat held {
    }, named{};
    if (::fstat(fd, &held) == 0 && ::stat(lock_path.c_str(), &named) == 0 &&
        held.st_dev == named.st_dev && held.st_ino == named.st_ino) {
      const std::string record = "pid " + std::to_string(::getpid()) + ", host " + HostName() +
                                 ", since " + UtcTimestamp() + ": " + OwnCommandLine() + "\n";
      // Best effort: the record only names the holder in another process's refusal.
      [[maybe_unused]] const bool recorded =
          ::ftruncate(fd, 0) == 0 && ::pwrite(fd, record.data(), record.size(), 0) > 0;
      return OutputLock(fd, lock_path);
    }
    ::close(fd);
    if (attempt > 100) throw IoError(lock_path.string() + ": cannot lock: the file keeps changing");
  }
}

OutputLock::OutputLock(OutputLock&& other) noexcept
    : fd_(other.fd_), lock_path_(std::move(other.lock_path_)) {
  other.fd_ = -1;
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  // Removed while still held, so no other process can lock the old file and count it as held.
  if (!lock_path_.empty()) ::unlink(lock_path_.c_str());
  ::close(fd_);
}

}  // namespace grop
