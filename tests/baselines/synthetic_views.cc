#include "synthetic_views.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

namespace grop::testing {

TexturedBox TexturedBox::Random(uint64_t seed, int n) {
  TexturedBox box;
  cv::RNG rng(seed * 2654435761u + 1);
  auto colour = [&] {
    return cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
  };
  for (int f = 0; f < 6; ++f) {
    // Fractal noise (octaves of random values, bicubically upsampled, amplitude halving with the
    // frequency doubling) gives every neighbourhood its own pattern, as natural textures do ...
    // The noise is mostly luminance (a grey pattern, tinted) so that the grey image that
    // detectors see keeps its contrast.
    cv::Mat acc(n, n, CV_32FC3, cv::Scalar::all(0));
    double amplitude = 1.0;
    for (int cells = 4; cells <= n / 4; cells *= 2, amplitude *= 0.7) {
      cv::Mat grey(cells, cells, CV_32F), tint(cells, cells, CV_32FC3), coarse, up;
      rng.fill(grey, cv::RNG::UNIFORM, -1.0, 1.0);
      rng.fill(tint, cv::RNG::UNIFORM, -0.3, 0.3);
      cv::merge(std::vector<cv::Mat>{grey, grey, grey}, coarse);
      coarse += tint;
      cv::resize(coarse, up, {n, n}, 0, 0, cv::INTER_CUBIC);
      acc += amplitude * up;
    }
    cv::Mat tex;
    cv::normalize(acc, acc, 0, 255, cv::NORM_MINMAX);
    acc.convertTo(tex, CV_8UC3);
    // ... and sharp-edged shapes give corners.
    for (int k = 0; k < 40; ++k) {
      const cv::Point c(rng.uniform(0, n), rng.uniform(0, n));
      const int r = rng.uniform(n / 50, n / 12);
      if (k % 2)
        cv::circle(tex, c, r, colour(), cv::FILLED, cv::LINE_AA);
      else
        cv::rectangle(tex, c, c + cv::Point(r, rng.uniform(n / 50, n / 12)), colour(), cv::FILLED);
    }
    cv::GaussianBlur(tex, tex, {0, 0}, 0.7);
    box.textures.push_back(tex);
  }
  return box;
}

cv::Mat RenderView(const TexturedBox& box, const Mat3& K, const Mat3& R, const Vec3& t, int size) {
  constexpr int kSuper = 2;
  // Centre convention: pixel centres at integers, so u_big = 2 u + 0.5.
  Mat3 S = Mat3::Identity();
  S(0, 0) = S(1, 1) = kSuper;
  S(0, 2) = S(1, 2) = 0.5 * (kSuper - 1);
  const Mat3 K_big = S * K;
  const int big = size * kSuper;
  cv::Mat canvas(big, big, CV_8UC3, cv::Scalar::all(0));
  const Vec3& h = box.half_extents;
  int face = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      const cv::Mat& tex = box.textures[face++ % box.textures.size()];
      Vec3 n = Vec3::Zero();
      n(axis) = sign;
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      Vec3 U = Vec3::Zero(), V = Vec3::Zero();
      U(a) = 2 * h(a);
      V(b) = 2 * h(b);
      if (U.cross(V).dot(n) < 0) std::swap(U, V);
      const Vec3 centre = n.cwiseProduct(h);
      const Vec3 c_cam = R * centre + t;
      if ((R * n).dot(c_cam) >= 0) continue;  // back face
      const Vec3 origin = centre - 0.5 * U - 0.5 * V;
      // Texture pixel (i, j) (centre convention) covers [i, i+1): the point at texture
      // coordinate (i + 0.5) / T along U.
      const double T = tex.cols;
      Mat3 M;
      M.col(0) = R * U / T;
      M.col(1) = R * V / T;
      M.col(2) = R * origin + t + 0.5 * (R * U + R * V) / T;
      const Mat3 H = K_big * M;
      cv::Mat Hcv;
      cv::eigen2cv(H, Hcv);
      cv::Mat warped, mask;
      cv::warpPerspective(tex, warped, Hcv, {big, big}, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      cv::warpPerspective(cv::Mat(tex.size(), CV_8U, cv::Scalar(255)), mask, Hcv, {big, big},
                          cv::INTER_NEAREST, cv::BORDER_CONSTANT);
      warped.copyTo(canvas, mask);
    }
  }
  cv::Mat out;
  cv::resize(canvas, out, {size, size}, 0, 0, cv::INTER_AREA);
  return out;
}

Mat3 AxisAngleDeg(const Vec3& axis, double deg) {
  return Eigen::AngleAxisd(RadFromDeg(deg), axis.normalized()).toRotationMatrix();
}

}  // namespace grop::testing
