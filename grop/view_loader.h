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

// All four steps: the method's input for one view.
ViewInput MakeViewInput(const std::filesystem::path& root, const PairView& view, int crop_size,
                        bool with_full_image);

}  // namespace grop
