// Turning a pair list's view into what a method sees: the image as the benchmark defines it
// (background composited, in-plane rotation applied) and its crop with the crop's intrinsics.
//
// The steps, in order (PROTOCOL.md, "Objaverse pairs" and "Crop"):
//  1. read `dataset root / view.image` (8-bit; grey, RGB or RGBA);
//  2. RGBA images are composited over the view's background (view.extra["background"], see
//     below; black when there is none) with the alpha blurred by a 3x3 Gaussian;
//  3. a non-zero `inplane_deg` rotates the image about the principal point (cx, cy) so that
//     camera-frame points move by RotZ(inplane_deg) (pair_list.h); K is unchanged (it requires
//     fx = fy and no skew, which make-pairs checks);
//  4. `bbox` is cropped as it is (crop.h), giving the crop and K_crop = A K.
//
// Backgrounds: view.extra["background"] is either absent, {"image": PATH} (relative to the
// dataset root, or absolute; resized to cover the view, then centre-cropped), or {"color":
// [r, g, b]} (0-255).
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

#include "grop/method.h"
#include "grop/pair_list.h"

namespace grop {

// The dataset root of a list: dataset.root, relative to the list file's folder when relative.
std::filesystem::path DatasetRoot(const PairList& list);

// Steps 1-3: the full image of a view, CV_8UC3 in RGB order. Throws IoError naming the image
// file when it is missing or cannot be decoded.
cv::Mat LoadViewImage(const std::filesystem::path& root, const PairView& view);

// Rotates an image about K's principal point so that camera-frame points move by RotZ(deg).
cv::Mat RotateInplane(const cv::Mat& image, const Mat3& K, double deg, int interpolation);

// The depth image of a view (docs/depth.md): `dataset root / view.depth`, a 16-bit single-channel
// PNG of `image_size` whose value times view.depth_scale is camera z in millimetres (0 = none),
// as CV_32FC1 metres, in-plane rotated like the image (nearest). Throws IoError naming the file
// when it is missing or unreadable, FormatError naming it when it is not 16-bit single-channel
// or not the RGB image's size. Empty when the view names no depth.
cv::Mat LoadViewDepth(const std::filesystem::path& root, const PairView& view, cv::Size image_size);

// The decoding step of LoadViewDepth on a file's bytes (the fuzz target's entry): `file` names it
// in errors; `expected` (0 x 0: any) is the RGB image's size.
cv::Mat DecodeDepthPng(const std::string& bytes, double depth_scale_mm, cv::Size expected,
                       const std::string& file);

// The object mask of a view, CV_8UC1 (255 = object), in-plane rotated like the image (nearest),
// from view.extra["mask"] (a path relative to the root). Empty when the view names none. Throws
// IoError / FormatError naming the file as LoadViewDepth does.
cv::Mat LoadViewMask(const std::filesystem::path& root, const PairView& view, cv::Size image_size);

struct ViewInputOptions {
  int crop_size = 256;
  bool full_image = false;  // MethodInfo::wants_full_images
  bool depth = false;       // MethodInfo::wants_depth
  bool mask = false;        // MethodInfo::wants_masks
};

// All four steps: the method's input for one view (and its depth and mask crops when asked).
ViewInput MakeViewInput(const std::filesystem::path& root, const PairView& view,
                        const ViewInputOptions& options);
ViewInput MakeViewInput(const std::filesystem::path& root, const PairView& view, int crop_size,
                        bool with_full_image);

}  // namespace grop
