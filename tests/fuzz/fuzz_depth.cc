// Fuzzes the depth-image reader (grop/view_loader.h: DecodeDepthPng, what LoadViewDepth runs on a
// list's `depth` file, docs/depth.md). The first byte picks the expected size (any, or 1 x 1 ..
// 4 x 4) and the depth scale; the rest is the file. A depth that decodes must be CV_32FC1 of the
// expected size, finite and >= 0 (0 = no surface).
#include <cmath>
#include <opencv2/core.hpp>

#include "fuzz_util.h"
#include "grop/view_loader.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int mode = data[0];
  const cv::Size expected =
      mode & 1 ? cv::Size() : cv::Size(((mode >> 1) & 3) + 1, ((mode >> 3) & 3) + 1);
  const double scales[] = {1.0, 0.1, 1e-300, 1e300, 0.0, -1.0, NAN, 0.05};
  const double scale = scales[(mode >> 5) & 7];
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  fuzz::ExpectOnly(
      [&] {
        const cv::Mat d = DecodeDepthPng(bytes, scale, expected, "fuzz_depth.png");
        if (d.type() != CV_32FC1) fuzz::Bug("depth is not CV_32FC1");
        if (expected.area() > 0 && d.size() != expected) fuzz::Bug("depth of another size");
        if (!(scale >= kMinDepthScaleMm && scale <= kMaxDepthScaleMm))
          fuzz::Bug("a depth scale out of range was accepted");
        for (int r = 0; r < d.rows; ++r)
          for (int c = 0; c < d.cols; ++c) {
            const float v = d.at<float>(r, c);
            if (!(v >= 0) || !std::isfinite(v))
              fuzz::Bug("a depth value is negative or not finite");
          }
      },
      "fuzz_depth.png");
  return 0;
}
