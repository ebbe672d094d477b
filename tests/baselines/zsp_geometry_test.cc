// ZSP's geometry without a network (baselines/zsp_geometry.h): the rigid fit on a synthetic scene
// of known rotation, RANSAC against outliers, lifting, and cyclical-distance matching on a turned
// descriptor grid.
#include "baselines/zsp_geometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>
#include <random>

#include "grop/error.h"

namespace grop::baselines {
namespace {

Mat3 AxisAngle(const Vec3& axis, double deg) {
  return Eigen::AngleAxisd(RadFromDeg(deg), axis.normalized()).toRotationMatrix();
}

// Points of an object about 2 m in front of a camera, and the same points in a second camera
// (R, t): X_q = R X_r + t.
struct Scene {
  std::vector<Vec3> ref, query;
  Mat3 R;
  Vec3 t;
};

Scene MakeScene(int n, const Mat3& R, const Vec3& t, uint32_t seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Scene s{{}, {}, R, t};
  for (int i = 0; i < n; ++i) {
    const Vec3 x(u(gen), u(gen), 2.0 + u(gen));
    s.ref.push_back(x);
    s.query.push_back(R * x + t);
  }
  return s;
}

TEST(ZspGeometryTest, RigidFitRecoversAKnownRotationExactly) {
  const Mat3 R = AxisAngle(Vec3(0.3, 1.0, -0.2), 37.0);
  const Scene s = MakeScene(40, R, Vec3(0.1, -0.05, 0.3), 1);
  Mat3 fitR;
  Vec3 fitt;
  ASSERT_TRUE(FitRigid(s.ref, s.query, &fitR, &fitt));
  EXPECT_LT((fitR - R).norm(), 1e-12);  // (acos near 1 would say 1e-6 degrees of rounding)
  EXPECT_LT((fitt - s.t).norm(), 1e-9);
  // Three points determine it too.
  ASSERT_TRUE(
      FitRigid({s.ref[0], s.ref[1], s.ref[2]}, {s.query[0], s.query[1], s.query[2]}, &fitR, &fitt));
  EXPECT_LT((fitR - R).norm(), 1e-12);
}

TEST(ZspGeometryTest, RansacRecoversTheRotationDespiteOutliers) {
  const Mat3 R = AxisAngle(Vec3(-0.5, 0.2, 1.0), 75.0);
  Scene s = MakeScene(60, R, Vec3(0.0, 0.2, -0.1), 2);
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  for (int i = 0; i < 25; ++i)  // 25 of 60 wrong (42%)
    s.query[i] = Vec3(u(gen), u(gen), 2.0 + u(gen));
  RigidRansacOptions o;
  const RigidFit fit = RigidRansac(s.ref, s.query, o, 7);
  ASSERT_TRUE(fit.ok) << fit.reason;
  EXPECT_EQ(fit.inliers, 35);
  EXPECT_LT((fit.R - R).norm(), 1e-12);
  for (int i = 0; i < 25; ++i) EXPECT_FALSE(fit.inlier[i]) << i;
  // Deterministic for a seed.
  const RigidFit again = RigidRansac(s.ref, s.query, o, 7);
  EXPECT_EQ(again.R, fit.R);
  EXPECT_EQ(again.inlier, fit.inlier);
}

TEST(ZspGeometryTest, RansacSaysWhyWithTooFewPoints) {
  const Scene s = MakeScene(4, Mat3::Identity(), Vec3::Zero(), 4);
  const RigidFit fit = RigidRansac(s.ref, s.query, {}, 1);
  EXPECT_FALSE(fit.ok);
  EXPECT_NE(fit.reason.find("4 lifted correspondences (need 6)"), std::string::npos) << fit.reason;
  // Collinear points: no rotation is determined; never a pose.
  std::vector<Vec3> line;
  for (int i = 0; i < 10; ++i) line.push_back(Vec3(0.1 * i, 0, 2));
  EXPECT_FALSE(RigidRansac(line, line, {}, 1).ok);
}

TEST(ZspGeometryTest, LiftPixelUsesTheNearestPixelsDepthAndK) {
  cv::Mat depth(4, 4, CV_32F, cv::Scalar(0));
  depth.at<float>(1, 2) = 2.0f;  // row 1, column 2
  Mat3 K;
  K << 100, 0, 1.5, 0, 100, 1.5, 0, 0, 1;
  Vec3 X;
  ASSERT_TRUE(LiftPixel(depth, K, cv::Point2d(2.2, 0.9), &X));
  EXPECT_NEAR(X.z(), 2.0, 1e-12);
  EXPECT_NEAR(X.x(), 2.0 * (2.2 - 1.5) / 100, 1e-12);
  EXPECT_NEAR(X.y(), 2.0 * (0.9 - 1.5) / 100, 1e-12);
  EXPECT_FALSE(LiftPixel(depth, K, cv::Point2d(0, 0), &X));    // no surface
  EXPECT_FALSE(LiftPixel(depth, K, cv::Point2d(-1, 1), &X));   // outside
  EXPECT_FALSE(LiftPixel(depth, K, cv::Point2d(3.6, 1), &X));  // rounds to column 4
}

// A grid of random unit descriptors, and the same grid turned by a quarter turn with its points
// moved accordingly: every reference point is its own best buddy, cyclical distance 0, and its
// match is where the turn took it.
TEST(ZspGeometryTest, CyclicalMatchingOnATurnedGridFindsEveryCellsImage) {
  const int n = 12;
  cv::Mat desc(n * n, 32, CV_32F);
  cv::randn(desc, 0, 1);
  for (int i = 0; i < desc.rows; ++i) cv::normalize(desc.row(i), desc.row(i));
  DescriptorSet ref, query;
  ref.descriptors = desc;
  query.descriptors.create(n * n, 32, CV_32F);
  std::vector<int> where(n * n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      ref.xy.emplace_back(4 * x + 1.5, 4 * y + 1.5);
      // Turned clockwise: (x, y) -> (n - 1 - y, x), stored in the turned grid's row order.
      const int tx = n - 1 - y, ty = x, j = ty * n + tx;
      where[y * n + x] = j;
    }
  query.xy.resize(n * n);
  for (int i = 0; i < n * n; ++i) {
    desc.row(i).copyTo(query.descriptors.row(where[i]));
    query.xy[where[i]] = cv::Point2d(4 * (where[i] % n) + 1.5, 4 * (where[i] / n) + 1.5);
  }
  const std::vector<CyclicalMatch> m = CyclicalDistanceMatches(ref, query, 50);
  ASSERT_EQ(m.size(), 50u);
  for (const CyclicalMatch& c : m) {
    EXPECT_EQ(c.query, where[c.ref]);
    EXPECT_EQ(c.back, c.ref);
    EXPECT_EQ(c.cyclical_px, 0.0);
    EXPECT_NEAR(c.similarity, 1.0, 1e-5);
  }
  // Ranked: cyclical distance, then similarity, then index.
  for (size_t i = 1; i < m.size(); ++i)
    EXPECT_TRUE(
        m[i - 1].cyclical_px < m[i].cyclical_px ||
        (m[i - 1].cyclical_px == m[i].cyclical_px && m[i - 1].similarity >= m[i].similarity));
}

TEST(ZspGeometryTest, CyclicalDistanceMeasuresTheRoundTrip) {
  // Reference a (0, 0), b (10, 0); query q. a -> q (a is q's best) and b -> q too, q -> a.
  DescriptorSet ref, query;
  ref.descriptors = (cv::Mat_<float>(2, 2) << 1, 0, 0.8f, 0.6f);
  ref.xy = {{0, 0}, {10, 0}};
  query.descriptors = (cv::Mat_<float>(1, 2) << 1, 0);
  query.xy = {{5, 5}};
  const auto m = CyclicalDistanceMatches(ref, query, 10);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].ref, 0);
  EXPECT_EQ(m[0].cyclical_px, 0.0);
  EXPECT_EQ(m[1].ref, 1);
  EXPECT_EQ(m[1].back, 0);
  EXPECT_DOUBLE_EQ(m[1].cyclical_px, 10.0);
  EXPECT_TRUE(CyclicalDistanceMatches(ref, DescriptorSet{}, 10).empty());
}

TEST(ZspGeometryTest, OptionsCheckNamesTheField) {
  RigidRansacOptions o;
  o.min_inliers = 2;
  EXPECT_THROW(o.Check(), UsageError);
}

}  // namespace
}  // namespace grop::baselines
