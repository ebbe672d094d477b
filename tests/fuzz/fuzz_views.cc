// Fuzzes views.json, the file `grop render` writes beside each object's views and
// `grop make-pairs --dataset` reads back (LoadRenderFolders, grop/datasets.h): the bytes are
// written as OBJ/views.json in a scratch dataset root with one real 4 x 4 image, 000.png, which
// the views may name (a view without a size takes it from its image). What loads must be
// usable: every view a rotation, a positive image size, paths inside the root.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_util.h"
#include "grop/datasets.h"
#include "grop/files.h"

using namespace grop;
namespace fs = std::filesystem;

namespace {

const fs::path& Root() {
  static const fs::path root = [] {
    const fs::path r = fuzz::TempDir() / "views-root";
    fs::create_directories(r / "obj");
    cv::imwrite((r / "obj" / "000.png").string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
    return r;
  }();
  return root;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fs::path& root = Root();
  WriteFileAtomic(root / "obj" / "views.json", std::string(fuzz::AsText(data, size)));
  fuzz::ExpectOnly(
      [&] {
        const Dataset d = LoadRenderFolders(root);
        for (const DatasetView& v : d.views) {
          if (!IsRotation(v.R, 1e-6)) fuzz::Bug("a view's R is not a rotation");
          if (v.width < 1 || v.height < 1) fuzz::Bug("an image size below 1");
          if (v.object != "obj") fuzz::Bug("a view of another object");
        }
      },
      "views.json");
  return 0;
}
