// A diagnostic, not part of the build: copies view folders with every colour image (NNN.png)
// shrunk by FACTOR (cv::INTER_AREA) and enlarged back to its size (cv::INTER_LINEAR), as a small
// object's crop is enlarged to 256 px; depth, masks and views.json are copied as they are, so a
// pair list whose dataset root points at DST gives the same pairs at the lower resolution. Used
// for docs/experiments.md, "Real LM-O: resolution and off-centre crops".
//
//   g++ -O2 -std=c++17 scripts/shrink_views.cc -o /tmp/shrink_views $(pkg-config --cflags --libs
//   opencv4) /tmp/shrink_views SRC DST FACTOR OBJECT...     (OBJECT: a view folder's name under
//   SRC)
#include <filesystem>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <string>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 5) {
    std::cerr << "usage: shrink_views SRC DST FACTOR OBJECT...\n";
    return 2;
  }
  const fs::path src = argv[1], dst = argv[2];
  const double factor = std::stod(argv[3]);
  if (!(factor > 0 && factor <= 1)) {
    std::cerr << "shrink_views: FACTOR must be in (0, 1]\n";
    return 2;
  }
  const std::regex colour("^[0-9]+\\.png$");
  for (int a = 4; a < argc; ++a) {
    const fs::path in = src / argv[a], out = dst / argv[a];
    fs::create_directories(out);
    for (const auto& e : fs::directory_iterator(in)) {
      const std::string name = e.path().filename().string();
      if (!std::regex_match(name, colour)) {
        fs::copy_file(e.path(), out / name, fs::copy_options::overwrite_existing);
        continue;
      }
      const cv::Mat img = cv::imread(e.path().string(), cv::IMREAD_UNCHANGED);
      if (img.empty()) {
        std::cerr << e.path().string() << ": cannot read\n";
        return 1;
      }
      cv::Mat small, back;
      cv::resize(img, small, cv::Size(), factor, factor, cv::INTER_AREA);
      cv::resize(small, back, img.size(), 0, 0, cv::INTER_LINEAR);
      if (!cv::imwrite((out / name).string(), back)) {
        std::cerr << (out / name).string() << ": cannot write\n";
        return 1;
      }
    }
  }
  return 0;
}
