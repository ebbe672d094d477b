#include "grop/rotation.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "grop/random.h"

namespace grop {

namespace {
constexpr double kPi = std::numbers::pi;

Mat3 RotationFromQuaternion(double w, double x, double y, double z) {
  // Unit quaternion (w, x, y, z) to matrix; Hamilton convention.
  Mat3 r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return r;
}
}  // namespace

double DegFromRad(double rad) {
  return rad * 180.0 / kPi;
}
double RadFromDeg(double deg) {
  return deg * kPi / 180.0;
}

double RotationAngle(const Mat3& r) {
  const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

double GeodesicAngle(const Mat3& a, const Mat3& b) {
  return RotationAngle(a.transpose() * b);
}
double GeodesicAngleDeg(const Mat3& a, const Mat3& b) {
  return DegFromRad(GeodesicAngle(a, b));
}

bool IsRotation(const Mat3& r, double tol, std::string* why) {
  if (!r.allFinite()) {
    if (why) *why = "has a NaN or infinite entry";
    return false;
  }
  const double ortho = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (ortho > tol) {
    if (why) {
      std::ostringstream s;
      s << "is not orthonormal (max |R^T R - I| = " << ortho << ", tolerance " << tol << ")";
      *why = s.str();
    }
    return false;
  }
  const double det = r.determinant();
  if (std::abs(det - 1.0) > tol) {
    if (why) {
      std::ostringstream s;
      s << "has determinant " << det << ", not +1";
      *why = s.str();
    }
    return false;
  }
  return true;
}

Mat3 NearestRotation(const Mat3& m) {
  Eigen::JacobiSVD<Mat3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 d = Mat3::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Vec6 SixDFromRotation(const Mat3& r) {
  Vec6 v;
  v << r.col(0), r.col(1);
  return v;
}

Mat3 RotationFromSixD(const Vec6& v) {
  if (!v.allFinite()) throw std::invalid_argument("6D rotation has a NaN or infinite entry");
  const Vec3 a1 = v.head<3>();
  const Vec3 a2 = v.tail<3>();
  const double n1 = a1.norm();
  if (n1 < 1e-12) throw std::invalid_argument("6D rotation: first column is zero");
  const Vec3 b1 = a1 / n1;
  const Vec3 u2 = a2 - b1.dot(a2) * b1;
  const double n2 = u2.norm();
  if (n2 < 1e-12 * std::max(1.0, a2.norm()))
    throw std::invalid_argument("6D rotation: columns are parallel");
  const Vec3 b2 = u2 / n2;
  Mat3 r;
  r.col(0) = b1;
  r.col(1) = b2;
  r.col(2) = b1.cross(b2);
  return r;
}

Mat3 RotX(double rad) {
  const double c = std::cos(rad), s = std::sin(rad);
  Mat3 r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}
Mat3 RotY(double rad) {
  const double c = std::cos(rad), s = std::sin(rad);
  Mat3 r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}
Mat3 RotZ(double rad) {
  const double c = std::cos(rad), s = std::sin(rad);
  Mat3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

Mat3 RandomRotation(Rng& rng) {
  // Shoemake (1992): q = (sqrt(1-u1) sin(2 pi u2), sqrt(1-u1) cos(2 pi u2),
  //                       sqrt(u1) sin(2 pi u3),   sqrt(u1) cos(2 pi u3)) is uniform on S^3.
  const double u1 = rng.Uniform(), u2 = rng.Uniform(), u3 = rng.Uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double x = a * std::sin(2 * kPi * u2), y = a * std::cos(2 * kPi * u2);
  const double z = b * std::sin(2 * kPi * u3), w = b * std::cos(2 * kPi * u3);
  return RotationFromQuaternion(w, x, y, z);
}

std::vector<Mat3> RandomRotations(int n, Rng& rng) {
  std::vector<Mat3> out;
  out.reserve(std::max(n, 0));
  for (int i = 0; i < n; ++i) out.push_back(RandomRotation(rng));
  return out;
}

namespace {
// A unit axis uniform on the sphere: three normal draws in the order z, y, x (random.h, "Order of
// draws"; RotationsNear's stream is pinned by a test, rotation_test.cc).
Eigen::Vector3d RandomAxis(Rng& rng) {
  const double z = rng.Normal(), y = rng.Normal(), x = rng.Normal();
  const Eigen::Vector3d axis(x, y, z);
  return axis.norm() < 1e-12 ? Eigen::Vector3d::UnitZ() : axis.normalized();
}
}  // namespace

std::vector<Mat3> RotationsNear(const Mat3& center, int n, double max_deg, Rng& rng) {
  std::vector<Mat3> out;
  out.reserve(std::max(n, 0));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d axis = RandomAxis(rng);
    const double theta = RadFromDeg(rng.Uniform(0.0, max_deg));
    out.push_back(center * Eigen::AngleAxisd(theta, axis).toRotationMatrix());
  }
  return out;
}

std::vector<Mat3> UniformRotationsWithin(const Mat3& center, int n, double max_deg, Rng& rng) {
  if (!(max_deg > 0 && max_deg <= 180))
    throw std::invalid_argument("UniformRotationsWithin: max_deg must be in (0, 180]");
  const double max_rad = RadFromDeg(max_deg);
  const double total = max_rad - std::sin(max_rad);  // the CDF's numerator at max_rad
  std::vector<Mat3> out;
  out.reserve(std::max(n, 0));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d axis = RandomAxis(rng);
    const double u = rng.Uniform();
    // theta - sin(theta) = u * total, increasing on [0, pi]: bisection to double precision (60
    // halvings of an interval under pi), which needs no starting guess near theta = 0, where
    // the function is flat (~ theta^3 / 6) and Newton's steps are poor.
    const double target = u * total;
    double lo = 0, hi = max_rad;
    for (int k = 0; k < 60; ++k) {
      const double mid = 0.5 * (lo + hi);
      (mid - std::sin(mid) < target ? lo : hi) = mid;
    }
    out.push_back(center * Eigen::AngleAxisd(0.5 * (lo + hi), axis).toRotationMatrix());
  }
  return out;
}

std::vector<Mat3> SuperFibonacciRotations(int n) {
  if (n < 1) throw std::invalid_argument("SuperFibonacciRotations: n must be at least 1");
  // Alexa (CVPR 2022), Algorithm 1: phi = sqrt(2), psi is the real root of psi^4 = psi + 4.
  constexpr double phi = 1.4142135623730951;
  constexpr double psi = 1.5337511687552042;
  std::vector<Mat3> out;
  out.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double s = i + 0.5;
    const double r = std::sqrt(s / n);
    const double big_r = std::sqrt(1.0 - s / n);
    const double alpha = 2 * kPi * s / phi;
    const double beta = 2 * kPi * s / psi;
    out.push_back(RotationFromQuaternion(big_r * std::cos(beta), r * std::sin(alpha),
                                         r * std::cos(alpha), big_r * std::sin(beta)));
  }
  return out;
}

EulerZXZ EulerZXZFromRotation(const Mat3& r) {
  // R = Rz(a) Rx(b) Rz(c) gives R22 = cos b, (R02, R12) = sin b (sin a, -cos a),
  // (R20, R21) = sin b (sin c, cos c).
  EulerZXZ e;
  e.b = std::acos(std::clamp(r(2, 2), -1.0, 1.0));
  const double sb = std::sin(e.b);
  if (sb > 1e-9) {
    e.a = std::atan2(r(0, 2), -r(1, 2));
    e.c = std::atan2(r(2, 0), r(2, 1));
  } else if (r(2, 2) > 0) {
    // b = 0: R = Rz(a + c); put the whole angle into c so that a = 0.
    e.a = 0;
    e.c = std::atan2(r(1, 0), r(0, 0));
  } else {
    // b = pi: R = Rz(a) Rx(pi) Rz(c) depends on c - a only.
    e.a = 0;
    e.c = std::atan2(-r(0, 1), r(0, 0));
  }
  return e;
}

Mat3 RotationFromEulerZXZ(const EulerZXZ& e) {
  return RotZ(e.a) * RotX(e.b) * RotZ(e.c);
}

Mat3 RemoveInplaneRotation(const Mat3& r) {
  EulerZXZ e = EulerZXZFromRotation(r);
  e.a = 0;
  return RotationFromEulerZXZ(e);
}

double NearestInplaneAngle(const Mat3& r) {
  const double s = r(1, 0) - r(0, 1), c = r(0, 0) + r(1, 1);
  return s == 0 && c == 0 ? 0.0 : std::atan2(s, c);
}

Mat3 CameraAxesChange(CameraAxes from, CameraAxes to) {
  const bool from_cv = from == CameraAxes::kOpenCV;
  const bool to_cv = to == CameraAxes::kOpenCV;
  if (from_cv == to_cv) return Mat3::Identity();
  return Eigen::Vector3d(1, -1, -1).asDiagonal();
}

Mat3 Mat3FromRowMajor(const double* v) {
  Mat3 m;
  m << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return m;
}

std::vector<double> RowMajor(const Mat3& m) {
  return {m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2)};
}

}  // namespace grop
