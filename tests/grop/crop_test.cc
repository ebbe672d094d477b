#include "grop/crop.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "grop/random.h"

namespace grop {
namespace {

Vec2 Project(const Mat3& k, const Vec3& p) {
  const Vec3 h = k * p;
  return h.head<2>() / h.z();
}

TEST(SquareBox, IsCentredOnTheBoxWithTheLongSide) {
  const Box b = SquareBox({100, 50, 40, 80}, 640, 480);
  EXPECT_DOUBLE_EQ(b.w, 80);
  EXPECT_DOUBLE_EQ(b.h, 80);
  EXPECT_DOUBLE_EQ(b.cx(), 120);
  EXPECT_DOUBLE_EQ(b.cy(), 90);
}

TEST(SquareBox, IsClippedToTheImage) {
  const Box b = SquareBox({0, 10, 20, 100}, 640, 480);  // square would start at x = -40
  EXPECT_DOUBLE_EQ(b.x, 0);
  EXPECT_DOUBLE_EQ(b.w, 60);
  EXPECT_DOUBLE_EQ(b.h, 100);
}

TEST(CropTransform, ProjectionWithCropKEqualsMappedFullProjection) {
  Rng rng(21);
  for (int i = 0; i < 200; ++i) {
    Mat3 k;
    k << rng.Uniform(300, 900), rng.Uniform(-1, 1), rng.Uniform(200, 400), 0, rng.Uniform(300, 900),
        rng.Uniform(150, 300), 0, 0, 1;
    const Box box{rng.Uniform(0, 300), rng.Uniform(0, 200), rng.Uniform(20, 300),
                  rng.Uniform(20, 300)};
    const auto t = CropTransform::FromBox(box, 256);
    const double z = rng.Uniform(0.5, 2.0), y = rng.Uniform(-0.2, 0.2), x = rng.Uniform(-0.2, 0.2);
    const Vec3 p(x, y, z);  // several draws never share a call's arguments: grop/random.h
    const Vec2 mapped = t.ToCrop(Project(k, p));
    const Vec2 direct = Project(t.CropK(k), p);
    EXPECT_LT((mapped - direct).norm(), 1e-6);
    EXPECT_LT((t.ToImage(mapped) - Project(k, p)).norm(), 1e-6);
  }
}

TEST(CropTransform, LongSideFillsTheCropAndTheShortSideIsCentred) {
  const auto t = CropTransform::FromBox({10, 20, 200, 100}, 256);
  EXPECT_DOUBLE_EQ(t.scale, 256.0 / 200.0);
  const Box c = t.ContentBox();
  EXPECT_DOUBLE_EQ(c.x, 0);
  EXPECT_DOUBLE_EQ(c.w, 256);
  EXPECT_DOUBLE_EQ(c.y, (256 - 128) / 2.0);
  // The box's edges map to the content box's edges (edge coordinates = centre + 0.5).
  const Vec2 tl = t.ToCrop({10 - 0.5, 20 - 0.5});
  EXPECT_NEAR(tl.x() + 0.5, c.x, 1e-9);
  EXPECT_NEAR(tl.y() + 0.5, c.y, 1e-9);
}

TEST(CropImage, SamplesTheImageWhereTheTransformSaysAndZeroesThePadding) {
  // A linear ramp is reproduced exactly by bilinear sampling, so each crop pixel must equal the
  // ramp at its preimage.
  cv::Mat img(480, 640, CV_32F);
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) img.at<float>(v, u) = 1.0f + u + 0.5f * v;
  const Box box{100.3, 80.7, 150.0, 90.0};
  const auto t = CropTransform::FromBox(box, 128);
  const cv::Mat crop = CropImage(img, t);
  ASSERT_EQ(crop.rows, 128);
  ASSERT_EQ(crop.cols, 128);
  const Box c = t.ContentBox();
  int inside = 0;
  for (int j = 0; j < 128; ++j) {
    for (int i = 0; i < 128; ++i) {
      const bool in =
          i + 0.5 >= c.x && i + 0.5 < c.x + c.w && j + 0.5 >= c.y && j + 0.5 < c.y + c.h;
      const float got = crop.at<float>(j, i);
      if (!in) {
        EXPECT_EQ(got, 0.0f) << i << "," << j;
        continue;
      }
      ++inside;
      const Vec2 p = t.ToImage({double(i), double(j)});
      EXPECT_NEAR(got, 1.0 + p.x() + 0.5 * p.y(), 2e-2) << i << "," << j;
    }
  }
  EXPECT_GT(inside, 128 * 70);
}

TEST(CropImage, ShrinkingFiltersFineTexture) {
  // A one-pixel checkerboard shrunk 8x must come out near its mean grey, not aliased patterns.
  cv::Mat img(512, 512, CV_8UC1);
  for (int v = 0; v < 512; ++v)
    for (int u = 0; u < 512; ++u) img.at<uint8_t>(v, u) = ((u + v) % 2) * 255;
  const cv::Mat crop = CropImage(img, CropTransform::FromBox({0, 0, 512, 512}, 64));
  cv::Scalar mean, stddev;
  cv::meanStdDev(crop(cv::Rect(4, 4, 56, 56)), mean, stddev);
  EXPECT_NEAR(mean[0], 127.5, 3);
  EXPECT_LT(stddev[0], 10);
}

TEST(CropImage, RejectsEmptyInput) {
  EXPECT_THROW(CropTransform::FromBox({0, 0, 0, 10}, 256), std::invalid_argument);
  EXPECT_THROW(CropImage(cv::Mat(), CropTransform::FromBox({0, 0, 10, 10}, 256)),
               std::invalid_argument);
}

TEST(JitterBox, ZeroNoiseKeepsTheBox) {
  Rng rng(1);
  const Box b{10, 20, 100, 100};
  EXPECT_EQ(JitterBox(b, 0.0, 640, 480, rng), b);
}

TEST(JitterBox, StatisticsAtNoise03MatchTheFormulaRanges) {
  // Far from the image border, so clipping never acts: s = w'/w in [1/1.3, 1.3],
  // centre offsets within +-0.15 w, and the three draws independent of each other.
  const double n = 0.3;
  const Box b{4000, 4000, 100, 100};
  double smin = 1e9, smax = 0, txmin = 1e9, txmax = -1e9, tymin = 1e9, tymax = -1e9;
  double txsum = 0;
  const int draws = 20000;
  for (int i = 0; i < draws; ++i) {
    Rng rng(99, "jitter/" + std::to_string(i));
    const Box j = JitterBox(b, n, 10000, 10000, rng);
    const double s = j.w / b.w;
    EXPECT_NEAR(j.h / b.h, s, 1e-9);  // one scale for both sides
    const double tx = (j.cx() - b.cx()) / b.w, ty = (j.cy() - b.cy()) / b.h;
    smin = std::min(smin, s);
    smax = std::max(smax, s);
    txmin = std::min(txmin, tx);
    txmax = std::max(txmax, tx);
    tymin = std::min(tymin, ty);
    tymax = std::max(tymax, ty);
    txsum += tx;
  }
  EXPECT_GE(smin, 1 / (1 + n) - 1e-12);
  EXPECT_LE(smax, 1 + n + 1e-12);
  EXPECT_NEAR(smin, 1 / (1 + n), 1e-3);
  EXPECT_NEAR(smax, 1 + n, 1e-3);
  EXPECT_GE(txmin, -0.5 * n - 1e-12);
  EXPECT_LE(txmax, 0.5 * n + 1e-12);
  EXPECT_NEAR(txmin, -0.5 * n, 1e-3);
  EXPECT_NEAR(tymax, 0.5 * n, 1e-3);
  EXPECT_NEAR(tymin, -0.5 * n, 1e-3);
  EXPECT_NEAR(txsum / draws, 0.0, 0.005);
}

TEST(JitterBox, SameKeyGivesTheSameBoxAndIsClipped) {
  const Box b{600, 440, 60, 60};
  Rng a(5, "jitter/p1/query"), c(5, "jitter/p1/query"), d(5, "jitter/p2/query");
  const Box ja = JitterBox(b, 0.3, 640, 480, a);
  EXPECT_EQ(ja, JitterBox(b, 0.3, 640, 480, c));
  EXPECT_NE(ja, JitterBox(b, 0.3, 640, 480, d));
  EXPECT_LE(ja.x + ja.w, 640.0);
  EXPECT_LE(ja.y + ja.h, 480.0);
}

}  // namespace
}  // namespace grop
