// Posed photo captures rendered by GROP's own renderer, written the way COLMAP and NeRF tools
// write them, for the capture protocol's tests (pairs/capture.h): the poses are exact, so the
// lists' ground truth can be checked against them.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "grop/rotation.h"

namespace grop::pairs::testing {

struct RenderedCapture {
  int width = 0, height = 0;
  Mat3 K = Mat3::Identity();       // GROP's convention (pixel centres at integers)
  std::vector<std::string> names;  // image names ("000.png"), sorted
  std::vector<Mat3> R;             // world-to-camera, OpenCV axes
  std::vector<Vec3> t;             // world-to-camera translation
  std::vector<cv::Mat> images;     // BGR, as written (before any distortion)
  std::vector<cv::Mat> masks;      // 255 = object
};

// A procedural test object at the world origin (unit box) seen from `views` cameras `distance`
// units away, all looking at the origin from different directions, each with some roll.
RenderedCapture RenderCapture(int views = 6, int width = 96, int height = 72,
                              double distance = 2.6);

// `dist` in OpenCV order (k1, k2, p1, p2): each image distorted with it (the pinhole render
// resampled where a camera with this distortion would see each pixel).
cv::Mat Distort(const cv::Mat& image, const Mat3& K, const std::vector<double>& dist);

// Writes the capture's images as dir/images/NAME (distorted with `dist` when not empty) and its
// model: COLMAP text or binary in dir/sparse/0 (model OPENCV with `dist`, PINHOLE without), or
// dir/transforms.json (camera-to-world in OpenGL axes; fl_x, fl_y, cx, cy, w, h, k1, k2, p1, p2).
void WriteImages(const RenderedCapture& c, const std::filesystem::path& dir,
                 const std::vector<double>& dist = {});
void WriteColmapText(const RenderedCapture& c, const std::filesystem::path& model_dir,
                     const std::vector<double>& dist = {});
void WriteColmapBinary(const RenderedCapture& c, const std::filesystem::path& model_dir,
                       const std::vector<double>& dist = {});
void WriteTransformsJson(const RenderedCapture& c, const std::filesystem::path& file,
                         const std::vector<double>& dist = {});

}  // namespace grop::pairs::testing
