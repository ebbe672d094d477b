#include "test_util.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

#include "grop/files.h"
#include "grop/random.h"

extern char** environ;

namespace grop::testing {

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "grop-test-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

int SpawnGrop(const std::vector<std::string>& args, const std::filesystem::path& out,
              const std::filesystem::path& err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> all = {GROP_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, GROP_BINARY, &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " GROP_BINARY);
  return pid;
}

int WaitFor(int pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

int WaitForAtMost(int pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

bool WaitForText(const std::filesystem::path& file, const std::string& text, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    std::ifstream in(file, std::ios::binary);
    const std::string s{std::istreambuf_iterator<char>(in), {}};
    if (s.find(text) != std::string::npos) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

bool ProcessExists(int pid) {
  return ::kill(pid, 0) == 0 || errno != ESRCH;
}

ProcessResult RunGrop(const std::vector<std::string>& args) {
  TempDir tmp;
  ProcessResult r;
  r.exit_code = WaitFor(SpawnGrop(args, tmp / "out", tmp / "err"));
  r.out = ReadFile(tmp / "out");
  r.err = ReadFile(tmp / "err");
  return r;
}

std::filesystem::path SharedDataDir() {
  std::filesystem::path p = std::filesystem::path(GROP_SHARED_DIR) / "data";
  std::error_code ec;
  return std::filesystem::is_directory(p, ec) ? p : std::filesystem::path();
}

PairList MakeSyntheticPairList(int n, const std::vector<std::string>& objects, uint64_t seed,
                               Averaging averaging) {
  PairList list;
  list.name = "synthetic-test";
  list.dataset = {{"kind", "synthetic"}, {"root", "."}};
  list.protocol = {{"seed", seed}, {"note", "made by the test suite"}};
  list.averaging = averaging;
  Rng rng(seed);
  Mat3 k;
  k << 572.4114, 0, 325.2611, 0, 573.57043, 242.04899, 0, 0, 1;
  for (int i = 0; i < n; ++i) {
    Pair p;
    char id[32];
    std::snprintf(id, sizeof id, "p%05d", i);
    p.id = id;
    p.object = objects[i % objects.size()];
    for (PairView* v : {&p.reference, &p.query}) {
      v->image = "images/" + p.object + "/" + std::to_string(rng.Below(1000)) + ".png";
      v->K = k;
      v->R = RandomRotation(rng);
      v->bbox = {rng.Uniform(0, 300), rng.Uniform(0, 200), rng.Uniform(50, 200),
                 rng.Uniform(50, 200)};
    }
    FinalizePair(p);
    list.pairs.push_back(std::move(p));
  }
  list.sha256 = CanonicalPairsSha256(PairsToJson(list.pairs));
  list.Reindex();
  return list;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

std::map<std::string, std::string> ReadTree(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      out[std::filesystem::relative(e.path(), dir).string()] = ReadFile(e.path());
  return out;
}

}  // namespace grop::testing
