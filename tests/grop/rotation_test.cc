#include "grop/rotation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "grop/random.h"
#include "grop/sha256.h"

namespace grop {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(GeodesicAngle, MatchesClosedFormRotationsAboutEachAxis) {
  for (double deg : {0.0, 1e-4, 15.0, 30.0, 89.9, 90.0, 135.0, 179.0, 180.0}) {
    const double rad = RadFromDeg(deg);
    EXPECT_NEAR(GeodesicAngleDeg(Mat3::Identity(), RotX(rad)), deg, 1e-6);
    EXPECT_NEAR(GeodesicAngleDeg(Mat3::Identity(), RotY(rad)), deg, 1e-6);
    EXPECT_NEAR(GeodesicAngleDeg(Mat3::Identity(), RotZ(rad)), deg, 1e-6);
  }
}

TEST(GeodesicAngle, IsSymmetricAndInvariantUnderCommonRotation) {
  Rng rng(7);
  for (int i = 0; i < 100; ++i) {
    const Mat3 a = RandomRotation(rng), b = RandomRotation(rng), c = RandomRotation(rng);
    EXPECT_NEAR(GeodesicAngle(a, b), GeodesicAngle(b, a), 1e-9);
    EXPECT_NEAR(GeodesicAngle(c * a, c * b), GeodesicAngle(a, b), 1e-9);
  }
}

TEST(GeodesicAngle, ClampsRoundingOutsideTheAcosDomain) {
  // trace slightly above 3 from rounding must give 0, not NaN.
  Mat3 r = Mat3::Identity() * (1.0 + 1e-12);
  EXPECT_EQ(RotationAngle(r), 0.0);
  Mat3 flip = RotX(kPi);
  flip *= (1.0 + 1e-12);
  EXPECT_NEAR(RotationAngle(flip), kPi, 1e-6);
}

TEST(SixD, RoundTripsRandomRotations) {
  Rng rng(1);
  for (int i = 0; i < 1000; ++i) {
    const Mat3 r = RandomRotation(rng);
    EXPECT_LT((RotationFromSixD(SixDFromRotation(r)) - r).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(SixD, GramSchmidtTurnsAnyNonDegenerateInputIntoARotation) {
  Rng rng(2);
  for (int i = 0; i < 100; ++i) {
    Vec6 v;
    for (int k = 0; k < 6; ++k) v[k] = rng.Normal();
    const Mat3 r = RotationFromSixD(v);
    EXPECT_TRUE(IsRotation(r, 1e-9));
    EXPECT_NEAR(r.col(0).dot(v.head<3>().normalized()), 1.0, 1e-12);  // first column kept
  }
}

TEST(SixD, RejectsDegenerateInput) {
  Vec6 zero = Vec6::Zero();
  EXPECT_THROW(RotationFromSixD(zero), std::invalid_argument);
  Vec6 parallel;
  parallel << 1, 2, 3, 2, 4, 6;
  EXPECT_THROW(RotationFromSixD(parallel), std::invalid_argument);
  Vec6 nan = Vec6::Constant(std::nan(""));
  EXPECT_THROW(RotationFromSixD(nan), std::invalid_argument);
}

TEST(RandomRotation, IsDeterministicForASeed) {
  Rng a(42), b(42), c(43);
  const Mat3 ra = RandomRotation(a), rb = RandomRotation(b), rc = RandomRotation(c);
  EXPECT_EQ(ra, rb);
  EXPECT_NE(ra, rc);
}

TEST(RandomRotation, AnglesFollowTheHaarMeasure) {
  // Under the Haar measure the rotation angle theta has density (1 - cos theta) / pi on [0, pi],
  // so P(theta < x) = (x - sin x) / pi. Kolmogorov-Smirnov statistic against it.
  Rng rng(123);
  const int n = 20000;
  std::vector<double> angles;
  for (int i = 0; i < n; ++i) {
    const Mat3 r = RandomRotation(rng);
    ASSERT_TRUE(IsRotation(r, 1e-9));
    angles.push_back(RotationAngle(r));
  }
  std::sort(angles.begin(), angles.end());
  double ks = 0;
  for (int i = 0; i < n; ++i) {
    const double cdf = (angles[i] - std::sin(angles[i])) / kPi;
    ks = std::max({ks, std::abs(cdf - double(i) / n), std::abs(cdf - double(i + 1) / n)});
  }
  // 1.63 / sqrt(n) is the 1% critical value of the KS test.
  EXPECT_LT(ks, 1.63 / std::sqrt(n));
}

TEST(RandomRotation, RotationAxesAreIsotropic) {
  // The image of the z axis, R * e_z, is uniform on the sphere: each coordinate has mean 0 and
  // variance 1/3.
  Rng rng(9);
  const int n = 20000;
  Vec3 mean = Vec3::Zero(), sq = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec3 d = RandomRotation(rng).col(2);
    mean += d;
    sq += d.cwiseProduct(d);
  }
  mean /= n;
  sq /= n;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(mean[k], 0.0, 0.02);
    EXPECT_NEAR(sq[k], 1.0 / 3.0, 0.01);
  }
}

// Largest distance from a set of probe rotations to their nearest grid rotation (degrees).
double CoveringRadiusDeg(const std::vector<Mat3>& grid, int probes) {
  Rng rng(5);
  double worst = 0;
  for (int i = 0; i < probes; ++i) {
    const Mat3 q = RandomRotation(rng);
    double best = 1e9;
    for (const auto& g : grid) best = std::min(best, GeodesicAngleDeg(q, g));
    worst = std::max(worst, best);
  }
  return worst;
}

TEST(SuperFibonacci, GridIsMadeOfRotationsForAnyN) {
  for (int n : {1, 2, 3, 17, 100, 4097}) {
    const auto g = SuperFibonacciRotations(n);
    ASSERT_EQ(g.size(), static_cast<size_t>(n));
    for (const auto& r : g) ASSERT_TRUE(IsRotation(r, 1e-9));
  }
  EXPECT_THROW(SuperFibonacciRotations(0), std::invalid_argument);
}

TEST(SuperFibonacci, SpacingShrinksAsNGrows) {
  const double r100 = CoveringRadiusDeg(SuperFibonacciRotations(100), 300);
  const double r1000 = CoveringRadiusDeg(SuperFibonacciRotations(1000), 300);
  const double r10000 = CoveringRadiusDeg(SuperFibonacciRotations(10000), 300);
  EXPECT_LT(r1000, r100);
  EXPECT_LT(r10000, r1000);
  // Covering radius ~ n^(-1/3): 10x more rotations shrink it by about 10^(1/3) = 2.15.
  EXPECT_GT(r100 / r10000, 3.0);
  // Uniform coverage: the angle histogram of the grid matches the Haar density like random ones.
  const auto g = SuperFibonacciRotations(20000);
  int below_90 = 0;
  for (const auto& r : g) below_90 += RotationAngle(r) < kPi / 2;
  // P(theta < pi/2) = (pi/2 - 1) / pi = 0.1817.
  EXPECT_NEAR(below_90 / 20000.0, (kPi / 2 - 1) / kPi, 0.005);
}

TEST(EulerZXZ, RoundTripsRandomRotations) {
  Rng rng(11);
  for (int i = 0; i < 1000; ++i) {
    const Mat3 r = RandomRotation(rng);
    EXPECT_LT((RotationFromEulerZXZ(EulerZXZFromRotation(r)) - r).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(EulerZXZ, HandlesGimbalLock) {
  for (double c : {0.3, -2.0}) {
    const Mat3 r0 = RotZ(0.7) * RotZ(c);  // b = 0
    EXPECT_LT((RotationFromEulerZXZ(EulerZXZFromRotation(r0)) - r0).cwiseAbs().maxCoeff(), 1e-9);
    const Mat3 r1 = RotZ(0.7) * RotX(kPi) * RotZ(c);  // b = pi
    EXPECT_LT((RotationFromEulerZXZ(EulerZXZFromRotation(r1)) - r1).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(RemoveInplaneRotation, ZeroesTheFirstAngleAndKeepsTheViewingDirection) {
  Rng rng(13);
  for (int i = 0; i < 1000; ++i) {
    const Mat3 r = RandomRotation(rng);
    const Mat3 f = RemoveInplaneRotation(r);
    ASSERT_TRUE(IsRotation(f, 1e-9));
    EXPECT_NEAR(EulerZXZFromRotation(f).a, 0.0, 1e-9);
    const Vec3 ez(0, 0, 1);
    EXPECT_LT((r.transpose() * ez - f.transpose() * ez).norm(), 1e-9);
    // Removing it twice changes nothing; an extra camera roll is removed too.
    EXPECT_LT((RemoveInplaneRotation(f) - f).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((RemoveInplaneRotation(RotZ(1.1) * r) - f).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(NearestInplaneAngle, IsTheTurnAboutZNearestTheRotation) {
  // A pure turn is read back exactly, half turns included.
  for (double phi : {0.0, 0.4, -1.3, 3.0, -3.0})
    EXPECT_NEAR(NearestInplaneAngle(RotZ(phi)), phi, 1e-12);
  Rng rng(17);
  for (int i = 0; i < 200; ++i) {
    const Mat3 r = RandomRotation(rng);
    const double phi = NearestInplaneAngle(r);
    // No other turn on a 0.5-degree grid is nearer to r (the nearest is the trace's maximiser).
    const double best = GeodesicAngle(RotZ(phi), r);
    for (int k = -360; k < 360; ++k)
      EXPECT_LE(best, GeodesicAngle(RotZ(kPi * k / 360.0), r) + 1e-9);
    // A camera roll on top of r adds to the angle.
    EXPECT_NEAR(std::remainder(NearestInplaneAngle(RotZ(0.5) * r) - phi - 0.5, 2 * kPi), 0.0, 1e-9);
  }
}

TEST(CameraAxes, BlenderAndOpenGLFlipYAndZAgainstOpenCV) {
  const Mat3 m = CameraAxesChange(CameraAxes::kBlender, CameraAxes::kOpenCV);
  EXPECT_EQ(m, Mat3(Eigen::Vector3d(1, -1, -1).asDiagonal()));
  EXPECT_EQ(CameraAxesChange(CameraAxes::kOpenCV, CameraAxes::kOpenGL), m);
  EXPECT_EQ(CameraAxesChange(CameraAxes::kOpenGL, CameraAxes::kBlender), Mat3::Identity());
  // A point in front of an OpenGL camera (negative z) is in front of the OpenCV one (positive z).
  const Vec3 p_gl(0.1, 0.2, -3.0);
  const Vec3 p_cv = CameraAxesChange(CameraAxes::kOpenGL, CameraAxes::kOpenCV) * p_gl;
  EXPECT_GT(p_cv.z(), 0);
  EXPECT_LT(p_cv.y(), 0);  // up in OpenGL is up in the image: negative y in OpenCV
}

TEST(IsRotation, NamesWhatIsWrong) {
  std::string why;
  EXPECT_TRUE(IsRotation(RotX(0.3), 1e-9, &why));
  EXPECT_FALSE(IsRotation(Mat3::Identity() * 2, 1e-3, &why));
  EXPECT_NE(why.find("orthonormal"), std::string::npos);
  Mat3 reflection = Mat3::Identity();
  reflection(2, 2) = -1;
  EXPECT_FALSE(IsRotation(reflection, 1e-3, &why));
  EXPECT_NE(why.find("determinant"), std::string::npos);
  Mat3 nan = Mat3::Identity();
  nan(0, 1) = std::nan("");
  EXPECT_FALSE(IsRotation(nan, 1e-3, &why));
  EXPECT_NE(why.find("NaN"), std::string::npos);
}

TEST(NearestRotation, ProjectsPerturbedMatricesBack) {
  Rng rng(3);
  const Mat3 r = RandomRotation(rng);
  Mat3 m = r;
  m(0, 0) += 1e-3;
  const Mat3 p = NearestRotation(m);
  EXPECT_TRUE(IsRotation(p, 1e-9));
  EXPECT_LT(GeodesicAngleDeg(p, r), 0.1);
}

// The rotations near a centre are drawn by the `ours` method's coarse-to-fine search and by the
// learned methods' training; their stream is pinned (the digest this code gave with GCC 12), so
// that a change of the order of draws (grop/random.h, "Order of draws"), or a compiler that
// evaluates a call's arguments in another order, shows here. CI also runs this program built by
// clang (scripts/fuzz.sh).
TEST(RotationsNear, StreamIsFixedAcrossCompilers) {
  Rng rng(3, "rotations-near/test");
  const std::vector<Mat3> r = RotationsNear(RotX(0.3), 16, 25.0, rng);
  std::string bytes;
  for (const Mat3& m : r) bytes.append(reinterpret_cast<const char*>(m.data()), sizeof(double) * 9);
  EXPECT_EQ(Sha256Hex(bytes), "79bd68d29410de6b7301af057ca5e080fb1ab871f7c555ac067d4d335866f8de");
}

// Hypotheses restricted to a ball (ours' max_deg) must stay uniform in volume inside it: every
// draw lies within the radius of its centre, and the share within a smaller radius r is the Haar
// measure's ratio (r - sin r) / (R - sin R), checked to 4 binomial standard deviations. At 180
// degrees that is the whole of SO(3): 18.2% of uniform rotations lie within 90 degrees.
TEST(UniformRotationsWithin, AreUniformInVolumeInsideTheBall) {
  const Mat3 center = RotY(0.7) * RotZ(-1.2);
  const int n = 20000;
  for (const double max_deg : {90.0, 30.0, 180.0}) {
    Rng rng(5, "uniform-within/" + std::to_string(max_deg));
    const std::vector<Mat3> r = UniformRotationsWithin(center, n, max_deg, rng);
    ASSERT_EQ(r.size(), static_cast<size_t>(n));
    const double half = max_deg / 2;
    int inside_half = 0;
    for (const Mat3& m : r) {
      ASSERT_TRUE(IsRotation(m, 1e-9));
      const double a = GeodesicAngleDeg(m, center);
      ASSERT_LE(a, max_deg + 1e-9);
      inside_half += a < half;
    }
    auto measure = [](double deg) { return RadFromDeg(deg) - std::sin(RadFromDeg(deg)); };
    const double p = measure(half) / measure(max_deg);
    const double sd = std::sqrt(p * (1 - p) / n);
    EXPECT_NEAR(static_cast<double>(inside_half) / n, p, 4 * sd) << max_deg;
  }
  Rng rng(1);
  EXPECT_THROW(UniformRotationsWithin(center, 4, 0.0, rng), std::invalid_argument);
  EXPECT_THROW(UniformRotationsWithin(center, 4, 181.0, rng), std::invalid_argument);
}

}  // namespace
}  // namespace grop
