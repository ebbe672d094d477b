// Two-view geometry without images: exact and noisy correspondences of random 3D points.
#include "baselines/relative_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "grop/error.h"
#include "grop/random.h"
#include "grop/virtual_camera.h"
#include "rendered_views.h"

namespace grop::baselines {
namespace {

struct TwoViews {
  Mat3 K_ref, K_query;
  Mat3 R_ref, R_query;  // object to camera
  Vec3 t_ref, t_query;
  std::vector<cv::Point2d> ref, query;
  Mat3 R_gt() const { return R_query * R_ref.transpose(); }
};

using grop::testing::CropK;

// Angle between two rotations, precise near zero (the acos of the trace loses digits below about
// 1e-6 degrees; the quaternion's atan2 does not).
double PreciseAngleDeg(const Mat3& a, const Mat3& b) {
  return DegFromRad(Eigen::AngleAxisd(Eigen::Quaterniond(a.transpose() * b)).angle());
}

cv::Point2d Project(const Mat3& K, const Mat3& R, const Vec3& t, const Vec3& X) {
  const Vec3 x = K * (R * X + t);
  return {x.x() / x.z(), x.y() / x.z()};
}

// n object points in a unit cube seen from two object-centred cameras 2.5-3 units away, the
// query's rotation `angle_deg` from the reference's; the crops have different intrinsics.
TwoViews MakeTwoViews(uint64_t seed, int n, double angle_deg, double noise_px = 0,
                      double outlier_fraction = 0) {
  Rng rng(seed);
  TwoViews v;
  v.K_ref = CropK(410, 127.5, 126);
  v.K_query = CropK(380, 130, 127.5);
  v.R_ref = RandomRotation(rng);
  // Several draws never share a call's arguments: grop/random.h, "Order of draws".
  const double az = rng.Normal(), ay = rng.Normal(), ax = rng.Normal();
  const Vec3 axis(ax, ay, az);
  v.R_query =
      Eigen::AngleAxisd(RadFromDeg(angle_deg), axis.normalized()).toRotationMatrix() * v.R_ref;
  v.t_ref = Vec3(0.05, -0.02, 2.5);
  v.t_query = Vec3(-0.03, 0.04, 3.0);
  for (int i = 0; i < n; ++i) {
    const double z = rng.Uniform(-0.5, 0.5), y = rng.Uniform(-0.5, 0.5), x = rng.Uniform(-0.5, 0.5);
    const Vec3 X(x, y, z);
    cv::Point2d a = Project(v.K_ref, v.R_ref, v.t_ref, X);
    cv::Point2d b = Project(v.K_query, v.R_query, v.t_query, X);
    if (rng.Uniform() < outlier_fraction) {
      b = {rng.Uniform(0, 256), rng.Uniform(0, 256)};
    } else if (noise_px > 0) {
      const double ay = rng.Normal(), ax = rng.Normal();
      a += noise_px * cv::Point2d(ax, ay);
      const double by = rng.Normal(), bx = rng.Normal();
      b += noise_px * cv::Point2d(bx, by);
    }
    v.ref.push_back(a);
    v.query.push_back(b);
  }
  return v;
}

class ExactTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ExactTest, ExactCorrespondencesGiveTheRotationBack) {
  RelativePoseOptions o;
  o.estimator = GetParam();
  double worst = 0;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    const TwoViews v = MakeTwoViews(seed, 100, 10.0 + 8.0 * seed);
    const RelativePoseResult r = EstimateRelativePose(v.ref, v.query, v.K_ref, v.K_query, o);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_EQ(r.num_inliers, 100);
    worst = std::max(worst, PreciseAngleDeg(r.R, v.R_gt()));
    // The translation direction too: query-camera position of the reference origin.
    const Vec3 t_gt = v.t_query - v.R_gt() * v.t_ref;
    EXPECT_GT(r.t.dot(t_gt.normalized()), 1 - 1e-6);
  }
  EXPECT_LT(worst, 1e-6) << "degrees";
}

INSTANTIATE_TEST_SUITE_P(Estimators, ExactTest,
                         ::testing::Values("magsac", "usac-default", "usac-accurate", "ransac"));

// 0.5 px of noise on both points, 30% outliers; the crops see the object under a ~20 degree
// field of view, where rotation and translation are hard to tell apart: the refinement matters
// (without it both estimators average about 4 degrees on these pairs, with it about 0.5).
TEST(RelativePoseTest, NoisyCorrespondencesWithOutliersStayWithinABound) {
  for (const std::string est : {"magsac", "ransac"}) {
    RelativePoseOptions o;
    o.estimator = est;
    o.threshold_px = 2.0;
    double sum = 0;
    for (uint64_t seed = 1; seed <= 10; ++seed) {
      const TwoViews v = MakeTwoViews(seed, 300, 30.0, /*noise_px=*/0.5, /*outliers=*/0.3);
      const RelativePoseResult r =
          EstimateRelativePose(v.ref, v.query, v.K_ref, v.K_query, o, std::to_string(seed));
      ASSERT_TRUE(r.ok) << r.reason;
      const double e = GeodesicAngleDeg(r.R, v.R_gt());
      sum += e;
      EXPECT_LT(e, 2.0) << est << ", seed " << seed;
      EXPECT_GT(r.num_inliers, 150);  // about 210 are inliers
      EXPECT_LT(r.num_inliers, 230);
    }
    EXPECT_LT(sum / 10, 1.0) << est;
  }
}

// Pins the convention: the reference camera sees the object unrotated (R_reference = I), the
// query camera sees it turned by -25 degrees about the camera's y axis (R_query = RotY(-25)).
// The result must be R_query R_reference^T = RotY(-25), not its transpose RotY(+25).
TEST(RelativePoseTest, RotationIsQueryFromReference) {
  TwoViews v;
  v.K_ref = v.K_query = CropK(400, 127.5, 127.5);
  v.R_ref = Mat3::Identity();
  v.R_query = RotY(RadFromDeg(-25));
  v.t_ref = v.t_query = Vec3(0, 0, 3);
  Rng rng(7);
  for (int i = 0; i < 80; ++i) {
    const double z = rng.Uniform(-0.5, 0.5), y = rng.Uniform(-0.5, 0.5), x = rng.Uniform(-0.5, 0.5);
    const Vec3 X(x, y, z);
    v.ref.push_back(Project(v.K_ref, v.R_ref, v.t_ref, X));
    v.query.push_back(Project(v.K_query, v.R_query, v.t_query, X));
  }
  const RelativePoseResult r =
      EstimateRelativePose(v.ref, v.query, v.K_ref, v.K_query, RelativePoseOptions());
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT(PreciseAngleDeg(r.R, RotY(RadFromDeg(-25))), 1e-6);
  EXPECT_NEAR(GeodesicAngleDeg(r.R, RotY(RadFromDeg(25))), 50, 1e-4);
  // And it maps reference-camera coordinates to query-camera coordinates: the object centre,
  // at (0, 0, 3) in the reference camera, lies along R (0, 0, 3) + s t in the query camera.
  const Vec3 c_query = v.R_query * Vec3::Zero() + v.t_query;
  const Vec3 from_ref = r.R * v.t_ref;
  const Vec3 residual = c_query - from_ref;  // must be parallel to t
  EXPECT_LT(residual.normalized().cross(r.t).norm(), 1e-6);
}

TEST(RelativePoseTest, SwappingTheViewsTransposesTheRotation) {
  const TwoViews v = MakeTwoViews(3, 200, 40.0, 0.3, 0.2);
  RelativePoseOptions o;
  const RelativePoseResult a = EstimateRelativePose(v.ref, v.query, v.K_ref, v.K_query, o, "p");
  const RelativePoseResult b = EstimateRelativePose(v.query, v.ref, v.K_query, v.K_ref, o, "p");
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_LT(GeodesicAngleDeg(a.R, b.R.transpose()), 0.2);
}

TEST(RelativePoseTest, IsDeterministicPerSeedKey) {
  const TwoViews v = MakeTwoViews(4, 200, 30.0, 1.0, 0.4);
  for (const std::string est : {"magsac", "ransac"}) {
    RelativePoseOptions o;
    o.estimator = est;
    const RelativePoseResult a = EstimateRelativePose(v.ref, v.query, v.K_ref, v.K_query, o, "x");
    const TwoViews other = MakeTwoViews(5, 100, 20.0, 1.0, 0.4);
    EstimateRelativePose(other.ref, other.query, other.K_ref, other.K_query, o, "y");
    const RelativePoseResult b = EstimateRelativePose(v.ref, v.query, v.K_ref, v.K_query, o, "x");
    EXPECT_EQ(a.R, b.R) << est;
    EXPECT_EQ(a.inlier_mask, b.inlier_mask) << est;
  }
}

TEST(RelativePoseTest, TooFewMatchesFallBackWithTheReason) {
  const TwoViews v = MakeTwoViews(6, 10, 20.0);
  const RelativePoseResult r =
      EstimateRelativePose(v.ref, v.query, v.K_ref, v.K_query, RelativePoseOptions());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("too few matches (10 matches"), std::string::npos) << r.reason;
  EXPECT_EQ(r.R, Mat3::Identity());
  // An off-centre pair of crops: the box centres sit left of and below the principal point.
  PairInput pair;
  pair.pair_id = "off-centre";
  for (ViewInput* view : {&pair.reference, &pair.query}) view->crop = cv::Mat(256, 256, CV_8UC3);
  pair.reference.K_crop << 300, 0, 200, 0, 300, 127.5, 0, 0, 1;
  pair.query.K_crop << 300, 0, 127.5, 0, 300, 40, 0, 0, 1;
  RelativePoseOptions o;
  const Prediction p = PredictionFrom(r, o, pair);
  EXPECT_EQ(p.status, Status::kFallback);
  EXPECT_EQ(p.R, Mat3::Identity());
  EXPECT_EQ(p.message, r.reason);
  // virtual_camera: the fallback is the identity read through the crops' virtual cameras.
  o.virtual_camera = true;
  const Prediction vc = PredictionFrom(r, o, pair);
  EXPECT_EQ(vc.status, Status::kFallback);
  EXPECT_EQ(vc.message, r.reason);
  EXPECT_LT((vc.R - CameraFromCrops(Mat3::Identity(), pair)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_GT(GeodesicAngleDeg(vc.R, Mat3::Identity()), 10.0);
}

TEST(RelativePoseTest, VirtualCameraChangesOnlyTheFallback) {
  const TwoViews v = MakeTwoViews(1, 200, 20.0);
  const RelativePoseResult r =
      EstimateRelativePose(v.ref, v.query, v.K_ref, v.K_query, RelativePoseOptions());
  ASSERT_TRUE(r.ok) << r.reason;
  PairInput pair;
  for (ViewInput* view : {&pair.reference, &pair.query}) view->crop = cv::Mat(256, 256, CV_8UC3);
  pair.reference.K_crop << 300, 0, 200, 0, 300, 127.5, 0, 0, 1;
  pair.query.K_crop = pair.reference.K_crop;
  RelativePoseOptions o;
  o.virtual_camera = true;
  const Prediction p = PredictionFrom(r, o, pair);
  EXPECT_EQ(p.status, Status::kOk);
  EXPECT_EQ(p.R, r.R);
}

TEST(RelativePoseTest, DegenerateInputFallsBackWithoutThrowing) {
  const Mat3 K = CropK(400, 127.5, 127.5);
  // Every point the same; then random points with no geometric relation.
  std::vector<cv::Point2d> same(50, cv::Point2d(100, 100));
  Rng rng(9);
  std::vector<cv::Point2d> a, b;
  for (int i = 0; i < 50; ++i) {
    const double ay = rng.Uniform(0, 256), ax = rng.Uniform(0, 256);
    a.emplace_back(ax, ay);
    const double by = rng.Uniform(0, 256), bx = rng.Uniform(0, 256);
    b.emplace_back(bx, by);
  }
  for (const std::string est : {"magsac", "ransac", "lmeds"}) {
    RelativePoseOptions o;
    o.estimator = est;
    o.min_inliers = 30;
    RelativePoseResult r;
    EXPECT_NO_THROW(r = EstimateRelativePose(same, same, K, K, o)) << est;
    EXPECT_FALSE(r.ok) << est;
    EXPECT_FALSE(r.reason.empty());
    EXPECT_NO_THROW(r = EstimateRelativePose(a, b, K, K, o)) << est;
    EXPECT_FALSE(r.ok) << est << ": " << r.num_inliers;
  }
}

TEST(RelativePoseTest, OptionsAreDeclaredAndChecked) {
  const auto specs = RelativePoseOptionSpecs();
  Options options("test", specs);
  const RelativePoseOptions o = RelativePoseOptionsFrom(options);
  EXPECT_EQ(o.estimator, "magsac");
  EXPECT_EQ(o.threshold_px, 1.0);
  EXPECT_FALSE(o.virtual_camera);  // the identity fallback, as PROTOCOL.md
  EXPECT_THROW(options.Set("estimator", "prosac"), UsageError);
  EXPECT_THROW(options.Set("threshold", -1.0), UsageError);
  RelativePoseOptions bad;
  bad.min_inliers = 4;
  EXPECT_THROW(bad.Check(), UsageError);
}

}  // namespace
}  // namespace grop::baselines
