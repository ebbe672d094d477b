#include "grop/exec_method.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/results.h"
#include "grop/runner.h"

extern char** environ;

namespace grop {

std::vector<std::string> SplitCommandLine(const std::string& cmd, const std::string& option,
                                          bool allow_empty) {
  std::vector<std::string> out;
  std::string cur;
  bool have = false;  // an argument has started (possibly empty: "")
  size_t i = 0;
  auto fail = [&](const std::string& what) {
    throw UsageError("method 'exec', option '" + Printable(option) + "': " + what + " in " +
                     Quoted(cmd));
  };
  while (i < cmd.size()) {
    const char c = cmd[i];
    if (c == ' ' || c == '\t' || c == '\n') {
      if (have) out.push_back(cur);
      cur.clear();
      have = false;
      ++i;
    } else if (c == '\'') {
      const size_t end = cmd.find('\'', i + 1);
      if (end == std::string::npos) fail("unterminated single quote");
      cur += cmd.substr(i + 1, end - i - 1);
      have = true;
      i = end + 1;
    } else if (c == '"') {
      have = true;
      ++i;
      bool closed = false;
      while (i < cmd.size()) {
        const char d = cmd[i];
        if (d == '"') {
          closed = true;
          ++i;
          break;
        }
        if (d == '\\' && i + 1 < cmd.size() && std::strchr("\"\\$`", cmd[i + 1])) {
          cur += cmd[i + 1];
          i += 2;
          continue;
        }
        cur += d;
        ++i;
      }
      if (!closed) fail("unterminated double quote");
    } else if (c == '\\') {
      if (i + 1 >= cmd.size()) fail("trailing backslash");
      cur += cmd[i + 1];
      have = true;
      i += 2;
    } else {
      cur += c;
      have = true;
      ++i;
    }
  }
  if (have) out.push_back(cur);
  if (out.empty() && !allow_empty) fail("empty command");
  return out;
}

namespace {

using Clock = std::chrono::steady_clock;

std::string Sanitize(const std::string& id) {
  std::string s;
  for (char c : id)
    s +=
        (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
  return s.substr(0, 100);
}

// An error row's prediction.
Prediction AnswerError(std::string message) {
  Prediction p;
  p.status = Status::kError;
  p.message = std::move(message);
  return p;
}

// The fields of an answer object (ParseExecAnswer).
Prediction ParseAnswerFields(const Json& a) {
  Prediction p;
  if (a.contains("status")) {
    const Json& s = a["status"];
    if (s == "ok")
      p.status = Status::kOk;
    else if (s == "fallback")
      p.status = Status::kFallback;
    else if (s == "error")
      p.status = Status::kError;
    else
      return AnswerError("malformed answer: status " + Printable(s.dump()) +
                         " is not one of \"ok\", \"fallback\", \"error\"");
  }
  if (a.contains("message")) {
    if (!a["message"].is_string()) return AnswerError("malformed answer: message is not a string");
    p.message = a["message"].get<std::string>();
  }
  if (p.status == Status::kError) {
    p.message = "plugin: " + (p.message.empty() ? std::string("error") : p.message);
    return p;
  }
  // A fallback row says why (docs/plugins.md); a plugin that does not gets this one.
  if (p.status == Status::kFallback && p.message.empty())
    p.message = "plugin: fallback, without a message";
  if (!a.contains("R")) return AnswerError("malformed answer: no \"R\" (9 numbers, row-major)");
  const Json& r = a["R"];
  if (!r.is_array()) return AnswerError("malformed answer: R is not an array of 9 numbers");
  if (r.size() != 9)
    return AnswerError("malformed answer: R has " + std::to_string(r.size()) +
                       " entries, expected 9 (row-major 3x3)");
  double v[9];
  for (size_t i = 0; i < 9; ++i) {
    if (!r[i].is_number())
      return AnswerError("malformed answer: R[" + std::to_string(i) +
                         "] is not a number: " + Printable(r[i].dump()));
    v[i] = r[i].get<double>();
  }
  p.R = Mat3FromRowMajor(v);
  if (!a.contains("score") || a["score"].is_null()) {
    p.score = std::nan("");
  } else if (a["score"].is_number()) {
    p.score = a["score"].get<double>();
  } else {
    return AnswerError("malformed answer: score is not a number: " + Printable(a["score"].dump()));
  }
  return p;
}

// One child process with pipes to its stdin and stdout.
class Child {
 public:
  ~Child() { Kill(); }

  // Throws MethodFatalError when the command cannot be started.
  void Start(const std::vector<std::string>& argv, int log_fd, int worker) {
    int in[2], out[2];
    if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0)
      throw MethodFatalError(std::string("exec: pipe: ") + std::strerror(errno));
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, in[0], 0);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    if (log_fd >= 0) posix_spawn_file_actions_adddup2(&fa, log_fd, 2);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t def, none;
    sigemptyset(&def);
    sigaddset(&def, SIGPIPE);
    sigaddset(&def, SIGINT);
    sigaddset(&def, SIGTERM);
    sigemptyset(&none);
    posix_spawnattr_setsigdefault(&attr, &def);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setpgroup(&attr, 0);
    posix_spawnattr_setflags(
        &attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
    std::vector<std::string> env_store;
    for (char** e = environ; *e; ++e) env_store.emplace_back(*e);
    env_store.push_back("PYTHONUNBUFFERED=1");
    env_store.push_back("GROP_EXEC_PROTOCOL=" + std::to_string(kExecProtocolVersion));
    env_store.push_back("GROP_WORKER=" + std::to_string(worker));
    std::vector<char*> env, args;
    for (auto& e : env_store) env.push_back(e.data());
    env.push_back(nullptr);
    std::vector<std::string> argv_store = argv;
    for (auto& a : argv_store) args.push_back(a.data());
    args.push_back(nullptr);
    pid_t pid = -1;
    const int rc = ::posix_spawnp(&pid, args[0], &fa, &attr, args.data(), env.data());
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
    ::close(in[0]);
    ::close(out[1]);
    if (rc != 0) {
      ::close(in[1]);
      ::close(out[0]);
      throw MethodFatalError("exec: cannot start " + Quoted(argv[0]) + ": " + std::strerror(rc));
    }
    pid_ = pid;
    // Non-blocking, so that Send can wait in poll() for room, a stop or its time limit.
    ::fcntl(in[1], F_SETFL, ::fcntl(in[1], F_GETFL) | O_NONBLOCK);
    to_ = in[1];
    from_ = out[0];
    buffer_.clear();
  }

  bool Running() const { return pid_ > 0; }
  int pid() const { return pid_; }

  enum class Sent { kSent, kClosed, kTimeout, kStopped };
  // Writes the whole line to the plugin's stdin. kClosed when the pipe is closed (the process
  // died). A plugin that stops reading fills the pipe (64 KiB) and would block a plain write():
  // the wait polls the pipe beside StopRequestFd, so a stop (kStopped) or `timeout_s` (> 0;
  // kTimeout) ends it as they end ReadLine's. The pipe is non-blocking (Start).
  Sent Send(const std::string& line, double timeout_s) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    const int stop_fd = StopRequestFd();
    size_t done = 0;
    while (done < line.size()) {
      const ssize_t n = ::write(to_, line.data() + done, line.size() - done);
      if (n > 0) {
        done += static_cast<size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) return Sent::kClosed;
      if (StopRequested()) return Sent::kStopped;
      int wait_ms = -1;
      if (timeout_s > 0) {
        const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
        if (left <= 0) return Sent::kTimeout;
        wait_ms = static_cast<int>(std::ceil(left * 1000));
      }
      if (stop_fd < 0 && (wait_ms < 0 || wait_ms > 100)) wait_ms = 100;
      pollfd p[2] = {{to_, POLLOUT, 0}, {stop_fd, POLLIN, 0}};
      if (::poll(p, stop_fd >= 0 ? 2 : 1, wait_ms) < 0 && errno != EINTR) return Sent::kClosed;
    }
    return Sent::kSent;
  }

  enum class Read { kLine, kEof, kTimeout, kTooLong, kStopped };
  // One line (without its newline); `timeout_s` <= 0 waits forever. A stop request (Ctrl-C,
  // SIGTERM: StopRequested) ends the wait at once with kStopped, in whichever thread the signal
  // landed: the poll watches StopRequestFd beside the plugin's stdout. A line the plugin has
  // already written by then is still returned.
  Read ReadLine(double timeout_s, std::string* line) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    constexpr size_t kMax = 16 << 20;
    const int stop_fd = StopRequestFd();
    bool drained = false;  // after a stop: what was already in the pipe has been read
    for (;;) {
      if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
        *line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        if (!line->empty() && line->back() == '\r') line->pop_back();
        return Read::kLine;
      }
      if (buffer_.size() > kMax) return Read::kTooLong;
      int wait_ms = -1;
      if (StopRequested()) {
        if (drained) return Read::kStopped;
        drained = true;
        wait_ms = 0;  // read what is there without waiting, then give up
      } else if (timeout_s > 0) {
        const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
        if (left <= 0) return Read::kTimeout;
        wait_ms = static_cast<int>(std::ceil(left * 1000));
      }
      // Without the self-pipe (it could not be made), look at the stop flag every 100 ms.
      if (stop_fd < 0 && (wait_ms < 0 || wait_ms > 100)) wait_ms = 100;
      pollfd p[2] = {{from_, POLLIN, 0}, {stop_fd, POLLIN, 0}};
      const int r = ::poll(p, stop_fd >= 0 ? 2 : 1, wait_ms);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) return Read::kEof;     // cannot happen with valid descriptors
      if (p[0].revents == 0) continue;  // a timeout or a stop: the checks above decide
      char buf[65536];
      const ssize_t n = ::read(from_, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return StopRequested() ? Read::kStopped : Read::kEof;
      buffer_.append(buf, static_cast<size_t>(n));
    }
  }

  // How the process ended, after waiting for it (it must have closed its stdout or been killed).
  std::string Reap() {
    if (pid_ <= 0) return "";
    int status = 0;
    // A process that closed stdout may still be exiting: wait a little, then kill it.
    for (int i = 0; i < 100; ++i) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) return Done(status);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(-pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
    return Done(status);
  }

  void Kill() {
    if (pid_ <= 0) return;
    ::kill(-pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    Done(status);
  }

  // Asks the process to end (EOF on its stdin), waits up to `grace_s`, then kills it.
  void Stop(double grace_s) {
    if (pid_ <= 0) return;
    ::close(to_);
    to_ = -1;
    int status = 0;
    const auto until = Clock::now() + std::chrono::duration<double>(grace_s);
    while (Clock::now() < until) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        ::kill(-pid_, SIGKILL);  // leftovers in its group
        Done(status);
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    Kill();
  }

 private:
  std::string Done(int status) {
    if (to_ >= 0) ::close(to_);
    if (from_ >= 0) ::close(from_);
    to_ = from_ = -1;
    pid_ = -1;
    if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status))
      return std::string("was killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
             strsignal(WTERMSIG(status)) + ")";
    return "ended";
  }
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  std::string buffer_;
};

class ExecMethod : public Method {
 public:
  explicit ExecMethod(const Options& o)
      : argv_(SplitCommandLine(o.String("cmd"))),
        timeout_s_(o.Double("timeout_s")),
        startup_timeout_s_(o.Double("startup_timeout_s")),
        keep_crops_(o.Bool("keep_crops")),
        send_depth_(o.Bool("depth")),
        max_crashes_(o.Int("max_consecutive_crashes")) {
    static std::once_flag once;
    std::call_once(once, [] { std::signal(SIGPIPE, SIG_IGN); });
    std::string tmpl = (std::filesystem::temp_directory_path() / "grop-exec-XXXXXX").string();
    if (!::mkdtemp(tmpl.data()))
      throw MethodFatalError(std::string("exec: cannot make a temporary folder: ") +
                             std::strerror(errno));
    dir_ = tmpl;
  }

  ~ExecMethod() override {
    // EOF on its stdin asks the plugin to end; after Ctrl-C it gets less time before the kill.
    child_.Stop(StopRequested() ? 0.5 : 2.0);
    if (log_fd_ >= 0) ::close(log_fd_);
    std::error_code ec;
    if (!keep_crops_) std::filesystem::remove_all(dir_, ec);
  }

  void Begin(const RunContext& ctx) override {
    worker_ = ctx.worker;
    if (ctx.time_limit_s > 0)
      timeout_s_ = timeout_s_ > 0 ? std::min(timeout_s_, ctx.time_limit_s) : ctx.time_limit_s;
    std::filesystem::path log;
    if (!ctx.results.empty()) {
      log = ctx.results;
      log =
          log.string().ends_with(".csv")
              ? std::filesystem::path(log.string().substr(0, log.string().size() - 4) + ".exec.log")
              : std::filesystem::path(log.string() + ".exec.log");
    } else {
      log = dir_ / "exec.log";
    }
    OpenLog(log);
    StartChild();
  }

  Prediction Predict(const PairInput& pair) override {
    if (log_fd_ < 0) OpenLog(dir_ / "exec.log");
    if (!child_.Running()) StartChild();
    const std::string stem = (dir_ / Sanitize(pair.pair_id)).string();
    const std::string ref = stem + ".reference.png", qry = stem + ".query.png";
    WriteCrop(ref, pair.reference.crop);
    WriteCrop(qry, pair.query.crop);
    std::vector<std::string> written = {ref, qry};
    Json req = {{"protocol", kExecProtocolVersion},
                {"pair_id", pair.pair_id},
                {"reference", ViewJson(ref, pair.reference, stem + ".reference", &written)},
                {"query", ViewJson(qry, pair.query, stem + ".query", &written)},
                {"time_limit_s", timeout_s_}};
    Prediction p = Exchange(pair.pair_id, req.dump() + "\n");
    if (!keep_crops_) {
      std::error_code ec;
      for (const auto& f : written) std::filesystem::remove(f, ec);
    }
    return p;
  }

 private:
  // With the `depth` option (protocol 1, optional fields; docs/depth.md): `depth` names a .npy
  // file (float32 little-endian, shape [height, width], camera z in metres, 0 = none) when the
  // view has depth, else null; `mask` a PNG (255 = object) when the view has a mask, else null.
  Json ViewJson(const std::string& path, const ViewInput& v, const std::string& stem,
                std::vector<std::string>* written) {
    Json j = {{"crop", path},
              {"width", v.crop.cols},
              {"height", v.crop.rows},
              {"K_crop", JsonFromMat3(v.K_crop)}};
    if (!send_depth_) return j;
    j["depth"] = nullptr;
    j["mask"] = nullptr;
    if (!v.depth.empty()) {
      const std::string f = stem + ".depth.npy";
      WriteDepthNpy(f, v.depth);
      written->push_back(f);
      j["depth"] = f;
    }
    if (!v.mask.empty()) {
      const std::string f = stem + ".mask.png";
      if (!cv::imwrite(f, v.mask, {cv::IMWRITE_PNG_COMPRESSION, 1}))
        throw MethodFatalError("exec: cannot write mask " + f);
      written->push_back(f);
      j["mask"] = f;
    }
    return j;
  }

  // NumPy's .npy version 1.0: magic, header length, a Python dict padded to 64 bytes, the data.
  static void WriteDepthNpy(const std::string& path, const cv::Mat& depth) {
    CV_Assert(depth.type() == CV_32FC1);
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                         std::to_string(depth.rows) + ", " + std::to_string(depth.cols) + "), }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::string bytes = std::string("\x93NUMPY\x01\x00", 8);
    bytes += static_cast<char>(header.size() & 0xff);
    bytes += static_cast<char>(header.size() >> 8);
    bytes += header;
    const cv::Mat c = depth.isContinuous() ? depth : depth.clone();
    bytes.append(reinterpret_cast<const char*>(c.data), c.total() * sizeof(float));
    try {
      WriteFileAtomic(path, bytes);
    } catch (const std::exception& e) {
      throw MethodFatalError(std::string("exec: cannot write depth ") + path + ": " + e.what());
    }
  }

  void WriteCrop(const std::string& path, const cv::Mat& rgb) {
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    if (!cv::imwrite(path, bgr, {cv::IMWRITE_PNG_COMPRESSION, 1}))
      throw MethodFatalError("exec: cannot write crop " + path);
  }

  void OpenLog(const std::filesystem::path& log) {
    if (log_fd_ >= 0) ::close(log_fd_);
    log_fd_ = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd_ < 0)
      throw MethodFatalError("exec: cannot open log " + log.string() + ": " + std::strerror(errno));
    log_path_ = log;
  }

  void Note(const std::string& what) {
    if (log_fd_ < 0) return;
    const std::string line =
        "[grop exec " + UtcTimestamp() + " worker " + std::to_string(worker_) + "] " + what + "\n";
    [[maybe_unused]] const ssize_t n = ::write(log_fd_, line.data(), line.size());
  }

  // Starts the process and waits for its ready line ({"ready": true}), so that loading a model
  // is never charged to a pair. A process that cannot get ready stops the run.
  void StartChild() {
    child_.Start(argv_, log_fd_, worker_);
    std::string cmd;
    for (const auto& a : argv_) cmd += (cmd.empty() ? "" : " ") + a;
    Note("started pid " + std::to_string(child_.pid()) + ": " + cmd);
    const std::string see = " (see " + log_path_.string() + ")";
    std::string line;
    const auto r = child_.ReadLine(startup_timeout_s_, &line);
    if (r == Child::Read::kStopped) {
      Note("stop requested: killing pid " + std::to_string(child_.pid()) + " before it was ready");
      child_.Kill();
      throw RunInterrupted("exec: stopped while the plugin was starting");
    }
    if (r == Child::Read::kTimeout) {
      child_.Kill();
      char buf[96];
      std::snprintf(buf, sizeof buf, "not ready within %g s (startup_timeout_s)",
                    startup_timeout_s_);
      throw MethodFatalError("exec: the plugin was " + std::string(buf) + "; killed" + see);
    }
    if (r != Child::Read::kLine) {
      const std::string how = child_.Reap();
      throw MethodFatalError("exec: the plugin " + how + " before it was ready" + see);
    }
    Json j;
    try {
      j = Json::parse(line);
    } catch (const Json::exception&) {
    }
    if (!j.is_object() || j.value("ready", Json()) != true) {
      child_.Kill();
      throw MethodFatalError("exec: the plugin's first line must be {\"ready\": true}, got \"" +
                             Printable(line, 120) + "\"" + see);
    }
    Note("pid " + std::to_string(child_.pid()) + " ready: " + Printable(line, 300));
  }

  // The process is gone or untrustworthy: note why, restart, and give the pair's error row.
  Prediction Restart(const std::string& pair_id, const std::string& why, bool crash) {
    Note("pair " + pair_id + ": " + why + "; restarting");
    if (crash) {
      if (max_crashes_ > 0 && ++consecutive_crashes_ >= max_crashes_)
        throw MethodFatalError("exec: the plugin crashed on " +
                               std::to_string(consecutive_crashes_) +
                               " pairs in a row; giving up (see " + log_path_.string() + ")");
    }
    child_.Kill();
    StartChild();
    return AnswerError(why + "; the plugin was restarted (log: " + log_path_.filename().string() +
                       ")");
  }

  Prediction Exchange(const std::string& pair_id, const std::string& request) {
    switch (child_.Send(request, timeout_s_)) {
      case Child::Sent::kSent:
        break;
      case Child::Sent::kClosed: {
        const std::string how = child_.Reap();
        return Restart(pair_id, "the plugin " + how + " before the request was sent", true);
      }
      case Child::Sent::kStopped:
        Note("stop requested: killing pid " + std::to_string(child_.pid()) +
             " while sending pair " + pair_id);
        child_.Kill();
        throw RunInterrupted("exec: stopped while sending pair " + pair_id + " to the plugin");
      case Child::Sent::kTimeout: {
        char buf[112];
        std::snprintf(buf, sizeof buf,
                      "the plugin did not read the request within the time limit of %g s; killed",
                      timeout_s_);
        return Restart(pair_id, buf, false);
      }
    }
    std::string line;
    for (;;) {
      const auto r = child_.ReadLine(timeout_s_, &line);
      if (r == Child::Read::kStopped) {
        // The pair is given up (no row: --resume runs it again) rather than waited for: a
        // plugin may take minutes per pair, or never answer.
        Note("stop requested: killing pid " + std::to_string(child_.pid()) + " during pair " +
             pair_id);
        child_.Kill();
        throw RunInterrupted("exec: stopped while the plugin worked on pair " + pair_id);
      }
      if (r == Child::Read::kTimeout) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "no answer within the time limit of %g s; killed",
                      timeout_s_);
        return Restart(pair_id, buf, false);
      }
      if (r == Child::Read::kEof) {
        const std::string how = child_.Reap();
        return Restart(pair_id, "the plugin " + how + " without answering", true);
      }
      if (r == Child::Read::kTooLong)
        return Restart(pair_id, "malformed answer: a line of more than 16 MiB", false);
      if (line.find_first_not_of(" \t") != std::string::npos) break;  // skip blank lines
    }
    ExecAnswer answer = ParseExecAnswer(line, pair_id);
    if (answer.resync) return Restart(pair_id, answer.prediction.message, false);
    consecutive_crashes_ = 0;
    return answer.prediction;
  }

  std::vector<std::string> argv_;
  double timeout_s_, startup_timeout_s_;
  bool keep_crops_;
  bool send_depth_;
  int64_t max_crashes_, consecutive_crashes_ = 0;
  int worker_ = 0;
  std::filesystem::path dir_, log_path_;
  int log_fd_ = -1;
  Child child_;
};

}  // namespace

ExecAnswer ParseExecAnswer(const std::string& line, const std::string& pair_id) {
  ExecAnswer out;
  Json a;
  try {
    a = Json::parse(line);
  } catch (const Json::exception&) {
    out.resync = true;
    out.prediction = AnswerError("malformed answer: not JSON: " + Quoted(line, 120));
    return out;
  }
  if (!a.is_object()) {
    out.resync = true;
    out.prediction = AnswerError("malformed answer: not a JSON object: " + Printable(line, 120));
    return out;
  }
  if (a.contains("pair_id") && a["pair_id"] != pair_id) {
    out.resync = true;
    out.prediction = AnswerError("malformed answer: it is for pair " +
                                 Printable(a["pair_id"].dump()) + ", expected " + Quoted(pair_id));
    return out;
  }
  out.prediction = ParseAnswerFields(a);
  return out;
}

void RegisterExecMethod(MethodRegistry& registry) {
  MethodInfo info;
  info.name = "exec";
  info.description =
      "An external process speaking JSON Lines on stdin/stdout (any language; docs/plugins.md)";
  info.options = {
      OptionSpec::String("cmd", "",
                         "the command to start, e.g. \"python3 my_method.py\" (no shell)"),
      OptionSpec::Double("timeout_s", 0.0,
                         "kill the process when a pair takes longer, seconds (0 = the run's "
                         "--time-limit, or none)",
                         0),
      OptionSpec::Double("startup_timeout_s", 600.0,
                         "how long the process may take to print its ready line, seconds (0 = "
                         "forever)",
                         0),
      OptionSpec::Int("crop_size", 256, "crop side, pixels", 8, 4096),
      OptionSpec::Bool("keep_crops", false, "keep the crop PNGs in the temporary folder"),
      OptionSpec::Bool("depth", false,
                       "send each view's depth crop (.npy, float32 metres) and mask crop (PNG) "
                       "where the list has them (docs/depth.md)"),
      OptionSpec::Int("max_consecutive_crashes", 5,
                      "stop the run when the process dies on this many pairs in a row (0 = never)",
                      0),
      OptionSpec::String("inputs", "",
                         "files the process's answers depend on (its script, model, config), "
                         "split like cmd: the provenance records each one's sha256 and "
                         "--resume refuses other contents")};
  info.crop_size_option = "crop_size";
  info.depth_option = "depth";
  // Each file under the name it was given: the runner hashes it (MethodInfo::input_files).
  info.input_files = [](const Options& o) {
    std::vector<std::pair<std::string, std::string>> files;
    for (const std::string& f : SplitCommandLine(o.String("inputs"), "inputs", true))
      files.emplace_back(f, f);
    return files;
  };
  registry.Register(info, [](const Options& o) -> std::unique_ptr<Method> {
    if (o.String("cmd").empty())
      throw UsageError("method 'exec' needs --set cmd=\"program args...\"");
    // A listed input that is not there would be recorded with sha256 null and never checked.
    for (const std::string& f : SplitCommandLine(o.String("inputs"), "inputs", true))
      if (!std::filesystem::is_regular_file(f))
        throw UsageError("method 'exec', option 'inputs': no file " + f);
    return std::make_unique<ExecMethod>(o);
  });
}

}  // namespace grop
