// Rotations and camera-axis conventions shared by every GROP module.
//
// Conventions (written once, here):
// - A rotation is a 3x3 double matrix. `R_cam_from_obj` (the "object-to-camera" rotation of BOP's
//   `cam_R_m2c`) maps object-frame vectors to camera-frame vectors: x_cam = R x_obj + t.
// - The relative rotation of a pair is dR = R_query * R_reference^T ("query from reference"), so
// that
//   R_query = dR * R_reference (PROTOCOL.md, "The task").
// - Angles are radians inside the library; degrees only at user-facing edges (files, CLI, reports),
//   where names say `_deg`.
// - Camera axes: OpenCV (x right, y down, z forward) everywhere at interfaces. OpenGL and Blender
//   cameras share one convention (x right, y up, looking down -z); converting either to OpenCV is
//   diag(1, -1, -1) applied on the camera side.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace grop {

class Rng;

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;
// The 6D rotation representation of Zhou, Barnes, Lu, Yang, Li, "On the Continuity of Rotation
// Representations in Neural Networks", CVPR 2019: the first two columns of R, stacked
// [R00, R10, R20, R01, R11, R21].
using Vec6 = Eigen::Matrix<double, 6, 1>;

double DegFromRad(double rad);
double RadFromDeg(double deg);

// Rotation angle of R in [0, pi]: acos(clamp((trace(R) - 1) / 2, -1, 1)).
double RotationAngle(const Mat3& r);
// Geodesic distance on SO(3) between a and b in radians: the angle of a^T b (PROTOCOL.md, Metric).
double GeodesicAngle(const Mat3& a, const Mat3& b);
double GeodesicAngleDeg(const Mat3& a, const Mat3& b);

// True when r is orthonormal with determinant +1 within tol (max-abs of r^T r - I and |det - 1|),
// and finite. On false, *why (when given) says what is wrong.
bool IsRotation(const Mat3& r, double tol = 1e-3, std::string* why = nullptr);
// Nearest rotation in the Frobenius norm (SVD, with the determinant fixed to +1).
Mat3 NearestRotation(const Mat3& m);

Vec6 SixDFromRotation(const Mat3& r);
// Gram-Schmidt of the two 3-vectors (Zhou et al., Eq. in Sec. 4.2). Throws std::invalid_argument
// when the columns are degenerate (zero or parallel) or not finite.
Mat3 RotationFromSixD(const Vec6& v);

// Rotation about an axis by `rad` (right-handed).
Mat3 RotX(double rad);
Mat3 RotY(double rad);
Mat3 RotZ(double rad);

// A rotation drawn uniformly (Haar measure) on SO(3): Shoemake's method, "Uniform random
// rotations", Graphics Gems III (1992), from three uniforms.
Mat3 RandomRotation(Rng& rng);
std::vector<Mat3> RandomRotations(int n, Rng& rng);

// n rotations center * Exp(theta * axis): axis uniform on the sphere, theta uniform in
// [0, max_deg] degrees (a local refinement set around a candidate; not uniform in volume).
std::vector<Mat3> RotationsNear(const Mat3& center, int n, double max_deg, Rng& rng);

// n rotations uniform (Haar) within the geodesic ball of max_deg degrees about `center`:
// center * Exp(theta * axis), axis uniform on the sphere, theta drawn from the Haar density of the
// angle restricted to [0, max_deg], p(theta) ~ 1 - cos(theta) (Miles, "On random rotations in
// R^3", Biometrika 1965), by inverting its CDF, proportional to theta - sin(theta). max_deg = 180
// is RandomRotations' distribution (other draws). Throws std::invalid_argument unless
// 0 < max_deg <= 180.
std::vector<Mat3> UniformRotationsWithin(const Mat3& center, int n, double max_deg, Rng& rng);

// An equivolumetric deterministic set of n rotations: super-Fibonacci spirals, Alexa, "Super-
// Fibonacci Spirals: Fast, Low-Discrepancy Sampling of SO(3)", CVPR 2022, Algorithm 1.
// Works for any n >= 1; the covering radius shrinks like n^(-1/3).
std::vector<Mat3> SuperFibonacciRotations(int n);

// ZXZ Euler angles with R = Rz(a) * Rx(b) * Rz(c); a and c in (-pi, pi], b in [0, pi].
// a is the in-plane angle (a rotation about the camera's z axis applied last).
struct EulerZXZ {
  double a = 0, b = 0, c = 0;
};
EulerZXZ EulerZXZFromRotation(const Mat3& r);
Mat3 RotationFromEulerZXZ(const EulerZXZ& e);
// R with its in-plane angle removed: Rx(b) * Rz(c) (PROTOCOL.md, LINEMOD pairs). The viewing
// direction in the object frame, R^T * (0, 0, 1), is unchanged.
Mat3 RemoveInplaneRotation(const Mat3& r);
// The angle phi (radians, in (-pi, pi]) of the rotation about the camera's z axis nearest to r:
// RotZ(phi) maximises trace(RotZ(phi)^T r) = cos(phi) (r00 + r11) + sin(phi) (r10 - r01) + r22,
// so phi = atan2(r10 - r01, r00 + r11) (0 when both vanish), and RotZ(-phi) r is the smallest
// rotation left once that turn is undone. Unlike the ZXZ angle a, it also takes in the angle c.
double NearestInplaneAngle(const Mat3& r);

enum class CameraAxes {
  kOpenCV,   // x right, y down, z forward (into the scene)
  kOpenGL,   // x right, y up, z backward
  kBlender,  // Blender's camera object: same axes as OpenGL
};
// M with x_to = M * x_from for camera-frame vectors. A world-to-camera [R|t] given in `from` axes
// becomes [M R | M t] in `to` axes (Zero123's `diag(1,-1,-1) * [R|t]`, PROTOCOL.md).
Mat3 CameraAxesChange(CameraAxes from, CameraAxes to);

// Row-major 9-vector <-> matrix, the layout of every GROP and BOP file.
Mat3 Mat3FromRowMajor(const double* v);
std::vector<double> RowMajor(const Mat3& m);

}  // namespace grop
