// Object crops as PROTOCOL.md ("Crop", "Box jitter") defines them.
//
// Pixel coordinates. Two conventions meet here and are kept apart by name:
// - Boxes use continuous *edge* coordinates: pixel column i covers [i, i + 1). A BOP box
//   (x, y, w, h) = (10, 20, 5, 5) covers columns 10..14, i.e. [10, 15).
// - Intrinsics K and points projected with them use OpenCV's *centre* convention: pixel column i
//   has its centre at u = i (so a 640-wide image has its centre at u = 319.5).
// The crop transform maps centre-convention image points to centre-convention crop points, so the
// crop's intrinsics are simply A * K (A below), and cv::warpAffine with A reproduces the crop.
#pragma once

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <optional>

#include "grop/rotation.h"

namespace grop {

class Rng;

// Axis-aligned box in edge coordinates, pixels: top-left (x, y), size (w, h).
struct Box {
  double x = 0, y = 0, w = 0, h = 0;
  double cx() const { return x + 0.5 * w; }
  double cy() const { return y + 0.5 * h; }
  bool operator==(const Box&) const = default;
};

// The box clipped to the image [0, width] x [0, height]. May be empty (w or h = 0).
Box ClipBox(const Box& b, int width, int height);
// Square of side max(w, h) about the box centre, then clipped to the image (PROTOCOL.md, Crop).
Box SquareBox(const Box& b, int width, int height);

// Bounding box (edge coordinates) of the non-zero pixels of an 8-bit mask, or nullopt when it has
// none: the object box of a rendered or annotated view.
std::optional<Box> MaskBoundingBox(const cv::Mat& mask);

// Box jitter of noise level n (PROTOCOL.md, Box jitter), applied to a (square) box:
//   s ~ U(1/(1+n), 1+n); tx, ty ~ U(-n/2, n/2); centre += (tx w, ty h); half-size = (w, h)/2 * s;
//   then clipped to the image. n = 0 returns the box clipped, and draws nothing.
// The draws are, in order: s, tx, ty. Seed `rng` from the pair id and view (DeriveSeed) so a
// pair's box does not depend on order or threads.
Box JitterBox(const Box& b, double n, int width, int height, Rng& rng);

// Maps centre-convention image pixels to crop pixels: p_crop = A * p_img (homogeneous).
// The box is scaled so its long side is `size` pixels and centred in the size x size crop
// (zero padding around it).
struct CropTransform {
  Box box;                          // the cropped box, image edge coordinates
  int size = 256;                   // crop side, pixels
  double scale = 1.0;               // crop pixels per image pixel
  double pad_x = 0.0, pad_y = 0.0;  // padding before the content, crop pixels (edge coords)
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();

  static CropTransform FromBox(const Box& box, int size);

  Vec2 ToCrop(const Vec2& p_img) const;
  Vec2 ToImage(const Vec2& p_crop) const;
  // The crop's intrinsics: K_crop = A * K.
  Mat3 CropK(const Mat3& k) const { return A * k; }
  // The region of the crop that holds image content (the rest is padding), crop edge coordinates.
  Box ContentBox() const { return {pad_x, pad_y, box.w * scale, box.h * scale}; }
};

// Crops `image` (any type and channel count OpenCV's warpAffine handles) to a size x size image
// with bilinear sampling; pixels outside the box or the image are zero. When the crop shrinks the
// image by more than 2x, the source is low-pass filtered first (Gaussian, sigma = (1/scale - 1)/2,
// as scikit-image's anti-aliasing) so that fine texture does not alias. Throws
// std::invalid_argument for an empty box or image.
cv::Mat CropImage(const cv::Mat& image, const CropTransform& t);
// The same crop sampled at the nearest source pixel, without the low-pass filter: for depth and
// masks, whose values must not be blended across a silhouette. Crop pixel (i, j) takes the source
// pixel nearest to A^-1 (i, j), so a crop pixel's value is the depth of a real source pixel and
// K_crop projects it.
cv::Mat CropImageNearest(const cv::Mat& image, const CropTransform& t);
cv::Mat CropImageWith(const cv::Mat& image, const CropTransform& t, bool nearest);

}  // namespace grop
