// Two-view test data for the feature-matching baselines, made without the renderer: a box with a
// random texture on each face, drawn by warping each face's texture with its homography
// (cv::warpPerspective) at 2x resolution and box-filtered down (anti-aliasing). The box is convex,
// so back-face culling alone resolves visibility. Swap this helper for the renderer (renderers/)
// once it lands: the tests only use RenderView's contract.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "grop/rotation.h"

namespace grop::testing {

struct TexturedBox {
  Vec3 half_extents = Vec3(0.5, 0.4, 0.3);  // object units
  std::vector<cv::Mat> textures;            // 6 faces, CV_8UC3 RGB, square

  // Random textures from `seed`: fractal colour noise with sharp-edged shapes on top.
  static TexturedBox Random(uint64_t seed, int texture_size = 256);
};

// The box seen by a camera with intrinsics K (centre convention, size x size pixels) and pose
// x_cam = R x_obj + t, on a black (zero) background. CV_8UC3 RGB.
cv::Mat RenderView(const TexturedBox& box, const Mat3& K, const Mat3& R, const Vec3& t, int size);

// Rotation of `deg` degrees about `axis` (normalised here).
Mat3 AxisAngleDeg(const Vec3& axis, double deg);

}  // namespace grop::testing
