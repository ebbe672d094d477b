#include "grop/crop.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "grop/random.h"

namespace grop {

Box ClipBox(const Box& b, int width, int height) {
  const double x0 = std::clamp(b.x, 0.0, static_cast<double>(width));
  const double y0 = std::clamp(b.y, 0.0, static_cast<double>(height));
  const double x1 = std::clamp(b.x + b.w, 0.0, static_cast<double>(width));
  const double y1 = std::clamp(b.y + b.h, 0.0, static_cast<double>(height));
  return {x0, y0, std::max(0.0, x1 - x0), std::max(0.0, y1 - y0)};
}

Box SquareBox(const Box& b, int width, int height) {
  const double side = std::max(b.w, b.h);
  return ClipBox({b.cx() - 0.5 * side, b.cy() - 0.5 * side, side, side}, width, height);
}

std::optional<Box> MaskBoundingBox(const cv::Mat& mask) {
  std::vector<cv::Point> nz;
  cv::findNonZero(mask, nz);
  if (nz.empty()) return std::nullopt;
  const cv::Rect r = cv::boundingRect(nz);
  return Box{double(r.x), double(r.y), double(r.width), double(r.height)};
}

Box JitterBox(const Box& b, double n, int width, int height, Rng& rng) {
  if (n < 0) throw std::invalid_argument("box jitter level must be >= 0");
  if (n == 0) return ClipBox(b, width, height);
  const double s = rng.Uniform(1.0 / (1.0 + n), 1.0 + n);
  const double tx = rng.Uniform(-0.5 * n, 0.5 * n);
  const double ty = rng.Uniform(-0.5 * n, 0.5 * n);
  const double cx = b.cx() + tx * b.w, cy = b.cy() + ty * b.h;
  const double hw = 0.5 * b.w * s, hh = 0.5 * b.h * s;
  return ClipBox({cx - hw, cy - hh, 2 * hw, 2 * hh}, width, height);
}

CropTransform CropTransform::FromBox(const Box& box, int size) {
  if (!(box.w > 0 && box.h > 0)) throw std::invalid_argument("crop box is empty");
  if (size < 1) throw std::invalid_argument("crop size must be at least 1");
  CropTransform t;
  t.box = box;
  t.size = size;
  t.scale = size / std::max(box.w, box.h);
  t.pad_x = 0.5 * (size - box.w * t.scale);
  t.pad_y = 0.5 * (size - box.h * t.scale);
  // Edge coordinates: e_crop = scale * (e_img - box.xy) + pad. With e = p + 0.5 (centre
  // convention p): p_crop = scale * p_img + scale * (0.5 - box.xy) + pad - 0.5.
  t.A = Eigen::Matrix3d::Identity();
  t.A(0, 0) = t.scale;
  t.A(1, 1) = t.scale;
  t.A(0, 2) = t.scale * (0.5 - box.x) + t.pad_x - 0.5;
  t.A(1, 2) = t.scale * (0.5 - box.y) + t.pad_y - 0.5;
  return t;
}

Vec2 CropTransform::ToCrop(const Vec2& p) const {
  return {A(0, 0) * p.x() + A(0, 2), A(1, 1) * p.y() + A(1, 2)};
}

Vec2 CropTransform::ToImage(const Vec2& p) const {
  return {(p.x() - A(0, 2)) / A(0, 0), (p.y() - A(1, 2)) / A(1, 1)};
}

cv::Mat CropImage(const cv::Mat& image, const CropTransform& t) {
  return CropImageWith(image, t, false);
}

cv::Mat CropImageNearest(const cv::Mat& image, const CropTransform& t) {
  return CropImageWith(image, t, true);
}

cv::Mat CropImageWith(const cv::Mat& image, const CropTransform& t, bool nearest) {
  if (image.empty()) throw std::invalid_argument("cannot crop an empty image");
  cv::Mat src = image;
  if (!nearest && t.scale < 0.5) {
    // Anti-aliasing: blur only the region that is sampled (plus a margin) to stay cheap.
    const double sigma = (1.0 / t.scale - 1.0) / 2.0;
    const int margin = static_cast<int>(std::ceil(3 * sigma)) + 2;
    const cv::Rect roi = cv::Rect(static_cast<int>(std::floor(t.box.x)) - margin,
                                  static_cast<int>(std::floor(t.box.y)) - margin,
                                  static_cast<int>(std::ceil(t.box.w)) + 2 * margin + 1,
                                  static_cast<int>(std::ceil(t.box.h)) + 2 * margin + 1) &
                         cv::Rect(0, 0, image.cols, image.rows);
    src = image.clone();
    cv::Mat region = src(roi);
    cv::GaussianBlur(image(roi), region, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
  }
  cv::Mat affine = (cv::Mat_<double>(2, 3) << t.A(0, 0), 0, t.A(0, 2), 0, t.A(1, 1), t.A(1, 2));
  cv::Mat out;
  cv::warpAffine(src, out, affine, cv::Size(t.size, t.size),
                 nearest ? cv::INTER_NEAREST : cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::Scalar::all(0));
  // Zero the padding: crop pixels whose centres fall outside the content box. The image beyond
  // the box is not part of the crop, even where it exists.
  const Box c = t.ContentBox();
  const int x0 = std::clamp(static_cast<int>(std::ceil(c.x - 0.5)), 0, t.size);
  const int y0 = std::clamp(static_cast<int>(std::ceil(c.y - 0.5)), 0, t.size);
  const int x1 = std::clamp(static_cast<int>(std::ceil(c.x + c.w - 0.5)), 0, t.size);
  const int y1 = std::clamp(static_cast<int>(std::ceil(c.y + c.h - 0.5)), 0, t.size);
  if (y0 > 0) out.rowRange(0, y0).setTo(cv::Scalar::all(0));
  if (y1 < t.size) out.rowRange(y1, t.size).setTo(cv::Scalar::all(0));
  if (x0 > 0) out.colRange(0, x0).setTo(cv::Scalar::all(0));
  if (x1 < t.size) out.colRange(x1, t.size).setTo(cv::Scalar::all(0));
  return out;
}

}  // namespace grop
