#include "baselines/relative_pose.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>

#include "grop/error.h"
#include "grop/random.h"
#include "grop/virtual_camera.h"

namespace grop::baselines {

namespace {

const std::vector<std::string> kEstimators = {"magsac", "usac-default", "usac-accurate", "ransac",
                                              "lmeds"};

cv::Mat ToCv(const Mat3& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

// UsacParams reproducing OpenCV's USAC_MAGSAC / USAC_DEFAULT / USAC_ACCURATE flag settings
// (calib3d/src/usac/ransac_solvers.cpp, setParameters), with our iterations and random state.
// The flag-based findEssentialMat overload fixes the iterations at 1000 and the state at 0.
cv::UsacParams UsacFor(const std::string& estimator, const RelativePoseOptions& o, int state) {
  cv::UsacParams p;
  p.confidence = o.confidence;
  p.maxIterations = o.max_iterations;
  p.threshold = o.threshold_px;
  p.randomGeneratorState = state;
  p.isParallel = false;  // the runner parallelises over pairs
  p.sampler = cv::SAMPLING_UNIFORM;
  p.neighborsSearch = cv::NEIGH_GRID;
  if (estimator == "magsac") {
    p.score = cv::SCORE_METHOD_MAGSAC;
    p.loMethod = cv::LOCAL_OPTIM_SIGMA;
    p.loSampleSize = 50;
    p.loIterations = 10;
  } else if (estimator == "usac-accurate") {
    p.score = cv::SCORE_METHOD_MSAC;
    p.loMethod = cv::LOCAL_OPTIM_GC;
    p.loSampleSize = 20;
    p.loIterations = 25;
  } else {  // usac-default
    p.score = cv::SCORE_METHOD_MSAC;
    p.loMethod = cv::LOCAL_OPTIM_INNER_AND_ITER_LO;
  }
  return p;
}

std::string Counts(int matches, int inliers) {
  return " (" + std::to_string(matches) + " matches, " + std::to_string(inliers) + " inliers)";
}

Mat3 Skew(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Rodrigues: exp of the skew matrix of w.
Mat3 ExpSO3(const Vec3& w) {
  const double a = w.norm();
  if (a < 1e-12) return Mat3::Identity() + Skew(w);
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

}  // namespace

bool InFrontOfBoth(const Mat3& R, const Vec3& t, const cv::Point2d& y_ref,
                   const cv::Point2d& y_query) {
  // Depths (l1, l2) with l2 b = l1 R a + t in the least-squares sense.
  const Vec3 Ra = R * Vec3(y_ref.x, y_ref.y, 1), b(y_query.x, y_query.y, 1);
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = Ra;
  A.col(1) = -b;
  const Eigen::Vector2d l = (A.transpose() * A).ldlt().solve(-A.transpose() * t);
  return l(0) > 0 && l(1) > 0;
}

int CountInliers(const std::vector<cv::Point2d>& y_ref, const std::vector<cv::Point2d>& y_query,
                 const Mat3& R, const Vec3& t, double threshold, std::vector<uint8_t>* mask) {
  const Mat3 E = Skew(t) * R;
  mask->assign(y_ref.size(), 0);
  int count = 0;
  for (size_t i = 0; i < y_ref.size(); ++i) {
    if (std::abs(SampsonError(E, y_ref[i], y_query[i])) > threshold) continue;
    if (!InFrontOfBoth(R, t, y_ref[i], y_query[i])) continue;
    (*mask)[i] = 1;
    ++count;
  }
  return count;
}

double SampsonError(const Mat3& E, const cv::Point2d& y_ref, const cv::Point2d& y_query) {
  const Vec3 a(y_ref.x, y_ref.y, 1), b(y_query.x, y_query.y, 1);
  const Vec3 Ea = E * a, Etb = E.transpose() * b;
  const double den = Ea.x() * Ea.x() + Ea.y() * Ea.y() + Etb.x() * Etb.x() + Etb.y() * Etb.y();
  return den > 0 ? b.dot(Ea) / std::sqrt(den) : 0.0;
}

int RefineRelativePose(const std::vector<cv::Point2d>& y_ref,
                       const std::vector<cv::Point2d>& y_query, const std::vector<uint8_t>& inliers,
                       double loss_scale, Mat3* R, Vec3* t) {
  std::vector<int> idx;
  for (size_t i = 0; i < inliers.size(); ++i)
    if (inliers[i]) idx.push_back(static_cast<int>(i));
  if (idx.size() < 5) return 0;
  const double c2 = loss_scale * loss_scale;
  // Cauchy loss rho(s) = c^2 log(1 + s / c^2) of the squared Sampson error s.
  auto cost = [&](const Mat3& Rk, const Vec3& tk, Eigen::VectorXd* res) {
    const Mat3 E = Skew(tk) * Rk;
    double total = 0;
    if (res) res->resize(static_cast<int>(idx.size()));
    for (size_t k = 0; k < idx.size(); ++k) {
      const double r = SampsonError(E, y_ref[idx[k]], y_query[idx[k]]);
      if (res) (*res)(static_cast<int>(k)) = r;
      total += c2 * std::log1p(r * r / c2);
    }
    return total;
  };
  // Update: R <- exp(w) R, t <- normalise(t + a b1 + b b2) with (b1, b2) a basis of t's tangent.
  auto apply = [](const Mat3& Rk, const Vec3& tk, const Eigen::Matrix<double, 5, 1>& d, Mat3* Rn,
                  Vec3* tn) {
    Vec3 b1 = tk.unitOrthogonal(), b2 = tk.cross(b1);
    *Rn = ExpSO3(d.head<3>()) * Rk;
    *tn = (tk + d(3) * b1 + d(4) * b2).normalized();
  };
  Mat3 Rk = *R;
  Vec3 tk = t->normalized();
  Eigen::VectorXd res;
  double current = cost(Rk, tk, &res);
  double lambda = 1e-3;
  int iterations = 0;
  for (; iterations < 50; ++iterations) {
    // Numerical Jacobian (central differences) of the 5 parameters; IRLS weights of the loss.
    const int m = static_cast<int>(idx.size());
    Eigen::MatrixXd J(m, 5);
    for (int p = 0; p < 5; ++p) {
      Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
      const double h = 1e-7;
      d(p) = h;
      Mat3 Rp, Rm;
      Vec3 tp, tm;
      apply(Rk, tk, d, &Rp, &tp);
      apply(Rk, tk, -d, &Rm, &tm);
      Eigen::VectorXd rp, rm;
      cost(Rp, tp, &rp);
      cost(Rm, tm, &rm);
      J.col(p) = (rp - rm) / (2 * h);
    }
    Eigen::VectorXd w(m);
    for (int k = 0; k < m; ++k) w(k) = 1.0 / (1.0 + res(k) * res(k) / c2);
    const Eigen::Matrix<double, 5, 5> H = J.transpose() * w.asDiagonal() * J;
    const Eigen::Matrix<double, 5, 1> g = J.transpose() * w.asDiagonal() * res;
    if (g.norm() < 1e-16) break;
    bool improved = false;
    while (lambda < 1e10) {
      Eigen::Matrix<double, 5, 5> A = H;
      A.diagonal() *= 1 + lambda;
      const Eigen::Matrix<double, 5, 1> d = A.ldlt().solve(-g);
      Mat3 Rn;
      Vec3 tn;
      apply(Rk, tk, d, &Rn, &tn);
      Eigen::VectorXd rn;
      const double next = cost(Rn, tn, &rn);
      if (next < current) {
        const bool converged = current - next < 1e-12 * current || d.norm() < 1e-14;
        Rk = Rn;
        tk = tn;
        res = rn;
        current = next;
        lambda = std::max(lambda * 0.1, 1e-12);
        improved = !converged;
        break;
      }
      lambda *= 10;
    }
    if (!improved) break;
  }
  *R = NearestRotation(Rk);
  *t = tk;
  return iterations;
}

void RelativePoseOptions::Check() const {
  auto bad = [](const std::string& m) { throw UsageError("relative pose: " + m); };
  if (std::find(kEstimators.begin(), kEstimators.end(), estimator) == kEstimators.end())
    bad("unknown estimator '" + estimator + "'");
  if (!(threshold_px > 0) || !std::isfinite(threshold_px)) bad("threshold must be > 0 pixels");
  if (!(confidence > 0 && confidence < 1)) bad("confidence must be in (0, 1)");
  if (max_iterations < 1) bad("max_iterations must be >= 1");
  if (min_inliers < 5) bad("min_inliers must be >= 5 (the 5-point solver's minimum)");
}

std::vector<cv::Point2d> NormalisePoints(const std::vector<cv::Point2d>& pts, const Mat3& K) {
  const Mat3 Kinv = K.inverse();
  std::vector<cv::Point2d> out;
  out.reserve(pts.size());
  for (const auto& p : pts) {
    const Vec3 y = Kinv * Vec3(p.x, p.y, 1.0);
    out.emplace_back(y.x() / y.z(), y.y() / y.z());
  }
  return out;
}

namespace {

// One robust estimate with `estimator`, its pose recovered, refined and judged (all but the
// argument checks of EstimateRelativePose). *model_inliers: the estimator's own inlier count.
RelativePoseResult EstimateWith(const std::string& estimator,
                                const std::vector<cv::Point2d>& pts_ref,
                                const std::vector<cv::Point2d>& pts_query,
                                const std::vector<cv::Point2d>& y_ref,
                                const std::vector<cv::Point2d>& y_query, const Mat3& K_ref,
                                const Mat3& K_query, const RelativePoseOptions& o,
                                const std::string& seed_key, int* model_inliers) {
  RelativePoseResult r;
  const int n = static_cast<int>(pts_ref.size());
  r.num_matches = n;
  r.inlier_mask.assign(n, 0);
  *model_inliers = 0;
  const uint64_t seed = DeriveSeed(o.seed, "essential/" + seed_key);

  cv::Mat E, mask;
  try {
    if (estimator == "ransac" || estimator == "lmeds") {
      // SuperGlue's estimate_pose: normalised points, identity K, threshold / mean focal length.
      const double f_mean = 0.25 * (K_ref(0, 0) + K_ref(1, 1) + K_query(0, 0) + K_query(1, 1));
      cv::theRNG().state = seed | 1;  // cv::RNG treats state 0 specially
      E = cv::findEssentialMat(y_ref, y_query, cv::Mat::eye(3, 3, CV_64F),
                               estimator == "ransac" ? cv::RANSAC : cv::LMEDS, o.confidence,
                               o.threshold_px / f_mean, o.max_iterations, mask);
    } else {
      const int state = static_cast<int>(seed & 0x7fffffff);
      E = cv::findEssentialMat(pts_ref, pts_query, ToCv(K_ref), ToCv(K_query), cv::noArray(),
                               cv::noArray(), mask, UsacFor(estimator, o, state));
    }
  } catch (const cv::Exception& e) {
    r.reason = std::string("essential matrix estimation failed: ") + e.what();
    return r;
  }
  if (E.empty() || E.cols != 3 || E.rows % 3 != 0 || mask.empty()) {
    r.reason = "no essential matrix found" + Counts(n, 0);
    return r;
  }
  mask.convertTo(mask, CV_8U);
  const int e_inliers = cv::countNonZero(mask);
  *model_inliers = e_inliers;
  if (e_inliers < o.min_inliers) {
    r.reason = "too few essential-matrix inliers" + Counts(n, e_inliers) + ", need " +
               std::to_string(o.min_inliers);
    return r;
  }

  // Some estimators return several solutions stacked (3k x 3); keep the one with the most points
  // passing the cheirality test, as SuperGlue does. The distance threshold is SuperGlue's too: a
  // point far away for a short baseline still constrains the rotation.
  int best = -1;
  cv::Mat best_R, best_t;
  for (int k = 0; k < E.rows / 3; ++k) {
    cv::Mat Ek = E.rowRange(3 * k, 3 * k + 3).clone();
    Ek.convertTo(Ek, CV_64F);
    const double norm = cv::norm(Ek);
    if (!(norm > 0) || !std::isfinite(norm)) continue;
    Ek /= norm;
    cv::Mat R, t, m = mask.clone(), triangulated;
    int good = 0;
    try {
      good = cv::recoverPose(Ek, y_ref, y_query, cv::Mat::eye(3, 3, CV_64F), R, t, 1e9, m,
                             triangulated);
    } catch (const cv::Exception&) {
      continue;
    }
    if (good > best) {
      best = good;
      best_R = R;
      best_t = t;
    }
  }
  if (best < 0) {
    r.reason = "degenerate essential matrix" + Counts(n, e_inliers);
    return r;
  }
  Mat3 R;
  cv::cv2eigen(best_R, R);
  Vec3 t;
  for (int i = 0; i < 3; ++i) t(i) = best_t.at<double>(i);
  if (!IsRotation(R, 1e-6) || !t.allFinite() || t.norm() == 0) {
    r.reason = "pose recovery gave no rotation";
    return r;
  }
  R = NearestRotation(R);
  t.normalize();
  // The inliers of the recovered pose, by our own test (Sampson distance below the threshold,
  // positive depth in both views), so that every estimator's result is judged alike; then, with
  // `refine`, two rounds of refinement on them, the inliers being recomputed after each.
  const double f_mean = 0.25 * (K_ref(0, 0) + K_ref(1, 1) + K_query(0, 0) + K_query(1, 1));
  const double thr = o.threshold_px / f_mean;
  best = CountInliers(y_ref, y_query, R, t, thr, &r.inlier_mask);
  for (int round = 0; o.refine && round < 2 && best >= 5; ++round) {
    Mat3 R1 = R;
    Vec3 t1 = t;
    RefineRelativePose(y_ref, y_query, r.inlier_mask, thr, &R1, &t1);
    std::vector<uint8_t> mask1;
    const int n1 = CountInliers(y_ref, y_query, R1, t1, thr, &mask1);
    if (n1 < best / 2) break;  // refinement went astray: keep the estimate
    R = R1;
    t = t1;
    best = n1;
    r.inlier_mask = mask1;
  }
  if (best < o.min_inliers) {
    r.reason = "too few inliers passing the cheirality check" + Counts(n, best) + ", need " +
               std::to_string(o.min_inliers);
    r.inlier_mask.assign(n, 0);
    return r;
  }
  // Identical points count once: a degenerate set (one point repeated) fits any E.
  std::set<std::pair<long, long>> distinct_ref, distinct_query;
  for (int i = 0; i < n; ++i) {
    if (!r.inlier_mask[i]) continue;
    distinct_ref.emplace(std::lround(2 * pts_ref[i].x), std::lround(2 * pts_ref[i].y));
    distinct_query.emplace(std::lround(2 * pts_query[i].x), std::lround(2 * pts_query[i].y));
  }
  const int distinct = static_cast<int>(std::min(distinct_ref.size(), distinct_query.size()));
  if (distinct < o.min_inliers) {
    r.reason = "degenerate: the inliers are only " + std::to_string(distinct) + " distinct points" +
               Counts(n, best) + ", need " + std::to_string(o.min_inliers);
    r.inlier_mask.assign(n, 0);
    return r;
  }
  r.ok = true;
  r.R = R;
  r.t = t;
  r.num_inliers = best;
  return r;
}

}  // namespace

RelativePoseResult EstimateRelativePose(const std::vector<cv::Point2d>& pts_ref,
                                        const std::vector<cv::Point2d>& pts_query,
                                        const Mat3& K_ref, const Mat3& K_query,
                                        const RelativePoseOptions& o, const std::string& seed_key) {
  RelativePoseResult r;
  const int n = static_cast<int>(pts_ref.size());
  r.num_matches = n;
  r.inlier_mask.assign(n, 0);
  if (pts_query.size() != pts_ref.size()) {
    r.reason = "reference and query point counts differ";
    return r;
  }
  if (n < o.min_inliers) {
    r.reason = "too few matches" + Counts(n, 0) + ", need " + std::to_string(o.min_inliers);
    return r;
  }
  const std::vector<cv::Point2d> y_ref = NormalisePoints(pts_ref, K_ref);
  const std::vector<cv::Point2d> y_query = NormalisePoints(pts_query, K_query);
  int model_inliers = 0;
  r = EstimateWith(o.estimator, pts_ref, pts_query, y_ref, y_query, K_ref, K_query, o, seed_key,
                   &model_inliers);
  // OpenCV's estimators score hypotheses by their epipolar inliers alone; on near-planar point
  // sets (one face of an object dominating) a spurious essential matrix of the 5-point solver can
  // fit them as well as the true one, and only the cheirality test tells them apart. When fewer
  // than 80% of the estimator's inliers survive it, a second opinion from the other family is
  // asked for, and the pose with more inliers kept.
  if (o.second_opinion && model_inliers >= o.min_inliers &&
      (!r.ok || r.num_inliers < 0.8 * model_inliers)) {
    const bool usac = o.estimator != "ransac" && o.estimator != "lmeds";
    int other_inliers = 0;
    RelativePoseResult other = EstimateWith(usac ? "ransac" : "magsac", pts_ref, pts_query, y_ref,
                                            y_query, K_ref, K_query, o, seed_key, &other_inliers);
    if (other.ok && (!r.ok || other.num_inliers > r.num_inliers)) r = std::move(other);
  }
  return r;
}

std::vector<OptionSpec> RelativePoseOptionSpecs(double default_threshold_px) {
  RelativePoseOptions d;
  d.threshold_px = default_threshold_px;
  return {
      OptionSpec::String("estimator", d.estimator,
                         "robust essential-matrix estimator (magsac = OpenCV USAC MAGSAC++)",
                         kEstimators),
      OptionSpec::Double("threshold", d.threshold_px,
                         "essential-matrix inlier threshold, pixels of the crop", 1e-3, 100),
      OptionSpec::Double("confidence", d.confidence, "robust estimator confidence", 0.5, 0.9999999),
      OptionSpec::Int("max_iterations", d.max_iterations, "robust estimator iterations", 1,
                      1000000),
      OptionSpec::Int("min_inliers", d.min_inliers,
                      "fewer matches or inliers than this: identity rotation, status fallback", 5,
                      100000),
      OptionSpec::Bool(
          "refine", d.refine,
          "refine R, t on the inliers (Sampson error, Cauchy loss, Levenberg-Marquardt)"),
      OptionSpec::Bool("second_opinion", d.second_opinion,
                       "when under 80% of E inliers pass the cheirality check, also try the "
                       "other estimator family (ransac / magsac), keep the better pose"),
      OptionSpec::Int("seed", 0, "seed of the robust estimator (mixed with the pair id)", 0,
                      2147483647),
      OptionSpec::Bool("virtual_camera", d.virtual_camera,
                       "the fallback is the identity read through the crops' virtual cameras "
                       "(grop/virtual_camera.h) instead of the identity; a matched answer is the "
                       "cameras' rotation either way"),
  };
}

RelativePoseOptions RelativePoseOptionsFrom(const Options& options) {
  RelativePoseOptions o;
  o.estimator = options.String("estimator");
  o.threshold_px = options.Double("threshold");
  o.confidence = options.Double("confidence");
  o.max_iterations = static_cast<int>(options.Int("max_iterations"));
  o.min_inliers = static_cast<int>(options.Int("min_inliers"));
  o.seed = static_cast<uint64_t>(options.Int("seed"));
  o.refine = options.Bool("refine");
  o.second_opinion = options.Bool("second_opinion");
  o.virtual_camera = options.Bool("virtual_camera");
  o.Check();
  return o;
}

Prediction PredictionFrom(const RelativePoseResult& result, const RelativePoseOptions& options,
                          const PairInput& pair) {
  Prediction p;
  if (result.ok) {
    p.R = result.R;
    p.score = result.num_inliers;
    p.status = Status::kOk;
  } else {
    p.R = options.virtual_camera ? CameraFromCrops(Mat3::Identity(), pair) : Mat3::Identity();
    p.score = 0;
    p.status = Status::kFallback;
    p.message = result.reason;
  }
  return p;
}

}  // namespace grop::baselines
