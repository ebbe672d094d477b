#include "baselines/zsp_geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "grop/error.h"
#include "grop/random.h"

namespace grop::baselines {

namespace {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

RowMatrixXf ToEigen(const cv::Mat& m) {
  CV_Assert(m.type() == CV_32FC1);
  RowMatrixXf out(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r)
    std::copy(m.ptr<float>(r), m.ptr<float>(r) + m.cols, out.row(r).data());
  return out;
}

}  // namespace

std::vector<CyclicalMatch> CyclicalDistanceMatches(const DescriptorSet& ref,
                                                   const DescriptorSet& query, int top_k) {
  const int na = ref.descriptors.rows, nb = query.descriptors.rows;
  if (na == 0 || nb == 0 || top_k <= 0) return {};
  if (ref.descriptors.cols != query.descriptors.cols)
    throw std::invalid_argument("zsp: descriptors of different lengths");
  if (static_cast<int>(ref.xy.size()) != na || static_cast<int>(query.xy.size()) != nb)
    throw std::invalid_argument("zsp: one point per descriptor");
  const RowMatrixXf a = ToEigen(ref.descriptors), b = ToEigen(query.descriptors);
  const Eigen::MatrixXf sim = a * b.transpose();  // na x nb cosines
  // Nearest neighbours both ways; the first index wins ties.
  std::vector<int> ab(na), ba(nb, 0);
  std::vector<float> best_b(nb, -std::numeric_limits<float>::infinity());
  for (int i = 0; i < na; ++i) {
    int best = 0;
    float bv = -std::numeric_limits<float>::infinity();
    for (int j = 0; j < nb; ++j) {
      const float v = sim(i, j);
      if (v > bv) bv = v, best = j;
      if (v > best_b[j]) best_b[j] = v, ba[j] = i;
    }
    ab[i] = best;
  }
  std::vector<CyclicalMatch> m(na);
  for (int i = 0; i < na; ++i) {
    CyclicalMatch& c = m[i];
    c.ref = i;
    c.query = ab[i];
    c.back = ba[c.query];
    c.cyclical_px = std::hypot(ref.xy[i].x - ref.xy[c.back].x, ref.xy[i].y - ref.xy[c.back].y);
    c.similarity = sim(i, c.query);
  }
  const int k = std::min(top_k, na);
  std::partial_sort(m.begin(), m.begin() + k, m.end(),
                    [](const CyclicalMatch& x, const CyclicalMatch& y) {
                      if (x.cyclical_px != y.cyclical_px) return x.cyclical_px < y.cyclical_px;
                      if (x.similarity != y.similarity) return x.similarity > y.similarity;
                      return x.ref < y.ref;
                    });
  m.resize(k);
  return m;
}

bool LiftPixel(const cv::Mat& depth, const Mat3& K, const cv::Point2d& uv, Vec3* point) {
  CV_Assert(depth.type() == CV_32FC1);
  const double fu = std::floor(uv.x + 0.5), fv = std::floor(uv.y + 0.5);
  if (!(fu >= 0 && fv >= 0 && fu < depth.cols && fv < depth.rows)) return false;
  const float z = depth.at<float>(static_cast<int>(fv), static_cast<int>(fu));
  if (!(z > 0) || !std::isfinite(z)) return false;
  *point = z * (K.inverse() * Vec3(uv.x, uv.y, 1.0));
  return true;
}

void RigidRansacOptions::Check() const {
  auto fail = [](const std::string& m) { throw UsageError("zsp: " + m); };
  if (iterations < 1) fail("ransac_iterations must be >= 1");
  if (!(inlier_threshold > 0)) fail("inlier_threshold must be > 0");
  if (min_inliers < 3) fail("min_inliers must be >= 3");
  if (refinements < 0) fail("refinements must be >= 0");
}

bool FitRigid(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, Mat3* R, Vec3* t) {
  const int n = static_cast<int>(src.size());
  if (n < 3 || dst.size() != src.size()) return false;
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (int i = 0; i < n; ++i) a.col(i) = src[i], b.col(i) = dst[i];
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, /*with_scaling=*/false);
  if (!T.allFinite()) return false;
  *R = T.topLeftCorner<3, 3>();
  *t = T.topRightCorner<3, 1>();
  return true;
}

RigidFit RigidRansac(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                     const RigidRansacOptions& o, uint64_t seed) {
  RigidFit fit;
  const int n = static_cast<int>(src.size());
  if (n != static_cast<int>(dst.size())) throw std::invalid_argument("zsp: src and dst differ");
  if (n < std::max(3, o.min_inliers)) {
    fit.reason = std::to_string(n) + " lifted correspondences (need " +
                 std::to_string(std::max(3, o.min_inliers)) + ")";
    return fit;
  }
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& p : src) centroid += p;
  centroid /= n;
  double ms = 0;
  for (const Vec3& p : src) ms += (p - centroid).squaredNorm();
  const double radius = std::sqrt(ms / n);
  if (!(radius > 0)) {
    fit.reason = "the reference points coincide";
    return fit;
  }
  const double thr = o.inlier_threshold * radius;
  fit.threshold = thr;
  auto score = [&](const Mat3& R, const Vec3& t, std::vector<char>* in, double* sum) {
    int count = 0;
    *sum = 0;
    for (int i = 0; i < n; ++i) {
      const double r = (R * src[i] + t - dst[i]).norm();
      const bool ok = r < thr;
      if (in) (*in)[i] = ok;
      if (ok) ++count, *sum += r;
    }
    return count;
  };
  Rng rng(seed);
  int best = -1;
  double best_sum = 0;
  Mat3 bestR = Mat3::Identity();
  Vec3 bestt = Vec3::Zero();
  const double min_area = 1e-4 * radius * radius;
  for (int it = 0; it < o.iterations; ++it) {
    // Three distinct indices, drawn one per statement (random.h: no two draws in one call).
    const int i0 = static_cast<int>(rng.Below(n));
    int i1 = static_cast<int>(rng.Below(n - 1));
    i1 += i1 >= i0;
    int i2 = static_cast<int>(rng.Below(n - 2));
    for (int lo : {std::min(i0, i1), std::max(i0, i1)}) i2 += i2 >= lo;
    const Vec3 e1 = src[i1] - src[i0], e2 = src[i2] - src[i0];
    if (e1.cross(e2).norm() < min_area) continue;  // nearly collinear: R is not determined
    Mat3 R;
    Vec3 t;
    if (!FitRigid({src[i0], src[i1], src[i2]}, {dst[i0], dst[i1], dst[i2]}, &R, &t)) continue;
    double sum = 0;
    const int c = score(R, t, nullptr, &sum);
    if (c > best || (c == best && sum < best_sum)) best = c, best_sum = sum, bestR = R, bestt = t;
  }
  if (best < o.min_inliers) {
    fit.reason = std::to_string(std::max(best, 0)) + " of " + std::to_string(n) +
                 " correspondences rigid inliers (need " + std::to_string(o.min_inliers) + ")";
    fit.inliers = std::max(best, 0);
    return fit;
  }
  fit.inlier.assign(n, 0);
  double sum = 0;
  int count = score(bestR, bestt, &fit.inlier, &sum);
  for (int r = 0; r < o.refinements; ++r) {
    std::vector<Vec3> a, b;
    for (int i = 0; i < n; ++i)
      if (fit.inlier[i]) a.push_back(src[i]), b.push_back(dst[i]);
    Mat3 R;
    Vec3 t;
    if (!FitRigid(a, b, &R, &t)) break;
    std::vector<char> in(n, 0);
    double s = 0;
    const int c = score(R, t, &in, &s);
    if (c < count) break;  // the refit lost inliers: keep the previous one
    bestR = R, bestt = t, count = c, sum = s, fit.inlier = std::move(in);
  }
  fit.ok = count >= o.min_inliers;
  fit.R = bestR;
  fit.t = bestt;
  fit.inliers = count;
  double ss = 0;
  for (int i = 0; i < n; ++i)
    if (fit.inlier[i]) ss += (bestR * src[i] + bestt - dst[i]).squaredNorm();
  fit.rms_residual = count > 0 ? std::sqrt(ss / count) : 0;
  if (!fit.ok) fit.reason = std::to_string(count) + " rigid inliers after refinement";
  return fit;
}

}  // namespace grop::baselines
