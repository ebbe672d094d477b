#include "run_fixture.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "grop/random.h"
#include "test_util.h"

namespace grop::testing {

PairList WriteRunnablePairList(const std::filesystem::path& dir, int n, uint64_t seed) {
  PairList list = MakeSyntheticPairList(n, {"cat", "duck"}, seed);
  std::set<std::string> images;
  for (const Pair& p : list.pairs) {
    images.insert(p.reference.image);
    images.insert(p.query.image);
  }
  for (const std::string& img : images) {
    const auto path = dir / img;
    std::filesystem::create_directories(path.parent_path());
    Rng rng(seed, img);
    // A colour, last channel drawn first: several draws never share a call's arguments
    // (grop/random.h, "Order of draws").
    auto colour = [&] {
      const double c2 = rng.Below(256), c1 = rng.Below(256), c0 = rng.Below(256);
      return cv::Scalar(c0, c1, c2);
    };
    cv::Mat m(480, 640, CV_8UC3, colour());
    for (int k = 0; k < 6; ++k) {
      const cv::Scalar c = colour();
      const int r = 20 + static_cast<int>(rng.Below(80));
      const int x = static_cast<int>(rng.Below(640)), y = static_cast<int>(rng.Below(480));
      cv::circle(m, {x, y}, r, c, -1);
    }
    cv::imwrite(path.string(), m, {cv::IMWRITE_PNG_COMPRESSION, 1});
  }
  WritePairList(dir / "pairs.json", list);
  return ReadPairList(dir / "pairs.json");
}

std::map<std::string, std::string> RowsWithoutTime(const std::filesystem::path& results_csv) {
  std::map<std::string, std::string> out;
  for (ResultRow row : ReadResults(results_csv).rows) {
    row.time_s = 0;
    row.line = 0;
    out[row.pair_id] = FormatResultRow(row);
  }
  return out;
}

}  // namespace grop::testing

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

extern char** environ;

namespace grop::testing {

size_t CompleteRows(const std::filesystem::path& results_csv) {
  std::error_code ec;
  if (!std::filesystem::exists(results_csv, ec)) return 0;
  try {
    return ReadResults(results_csv).rows.size();
  } catch (const std::exception&) {
    return 0;  // header not written yet
  }
}

}  // namespace grop::testing

namespace grop::testing {

int RunProgram(const std::vector<std::string>& args, const std::filesystem::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> all = args;
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + args[0]);
  return WaitFor(pid);
}

}  // namespace grop::testing
