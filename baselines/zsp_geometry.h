// The geometry of ZSP (Goodwin, Vaze, Havoutis, Posner: "Zero-Shot Category-Level Object Pose
// Estimation", ECCV 2022), without a network: cyclical-distance correspondences between two
// descriptor maps, their lifting to 3D with depth, and the rigid fit by RANSAC. The `zsp` method
// (zsp.h) feeds it XFeat's dense descriptors; these functions are LibTorch-free so that they can
// be tested (tests/baselines/zsp_test.cc) and fuzzed alone.
//
// Frames: every 3D point is in its own camera's frame (OpenCV axes, metres). The rigid fit maps
// the reference camera's points onto the query camera's: X_q = R X_r + t, so R is the relative
// rotation "query from reference" of PROTOCOL.md (R_query R_reference^T), whatever the object.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "grop/rotation.h"

namespace grop::baselines {

// One view's descriptors at points: `descriptors` is N x D (CV_32F), each row L2-normalised;
// `xy` the N points in crop pixels (centre convention, crop.h).
struct DescriptorSet {
  cv::Mat descriptors;
  std::vector<cv::Point2d> xy;
};

// A correspondence by cyclical distance (ZSP, Sec. 3.2): from reference point `ref`, its nearest
// neighbour in the query by cosine similarity is `query`, whose nearest neighbour back in the
// reference is `back`; `cyclical_px` = |xy_ref[ref] - xy_ref[back]| (0 for best buddies, mutual
// nearest neighbours), `similarity` = the cosine of (ref, query).
struct CyclicalMatch {
  int ref = 0, query = 0, back = 0;
  double cyclical_px = 0, similarity = 0;
};

// Every reference point's cyclical match, ranked by cyclical distance (ascending), ties by
// similarity (descending), then by reference index: the `top_k` first (ZSP keeps the K best).
// Deterministic (plain loops, no threads); empty when either set is empty.
std::vector<CyclicalMatch> CyclicalDistanceMatches(const DescriptorSet& ref,
                                                   const DescriptorSet& query, int top_k);

// A crop pixel lifted with its depth: z * K^-1 (u, v, 1), z the depth (metres) at the pixel
// nearest (u, v); false when that pixel is outside the map or its depth is 0 (no surface).
bool LiftPixel(const cv::Mat& depth, const Mat3& K, const cv::Point2d& uv, Vec3* point);

struct RigidRansacOptions {
  int iterations = 1000;          // three-point hypotheses drawn
  double inlier_threshold = 0.1;  // residual |R X_r + t - X_q| below this many times the
                                  // reference points' RMS distance from their centroid
  int min_inliers = 6;            // fewer: no pose (the caller falls back)
  int refinements = 3;            // least-squares refits on the inliers
  void Check() const;             // throws UsageError naming the field
};

struct RigidFit {
  bool ok = false;
  Mat3 R = Mat3::Identity();  // query from reference
  Vec3 t = Vec3::Zero();
  int inliers = 0;
  double threshold = 0;      // the absolute inlier threshold used, metres
  double rms_residual = 0;   // over the inliers, metres
  std::vector<char> inlier;  // per correspondence
  std::string reason;        // why not ok
};

// The least-squares rigid transform (no scale) taking src onto dst (Umeyama 1991, through
// Eigen::umeyama), as R and t; needs >= 3 points not on a line (else R is the identity).
bool FitRigid(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, Mat3* R, Vec3* t);

// RANSAC over three-point rigid fits (Eigen::umeyama, no scale) from `seed`: the hypothesis with
// the most inliers (ties: the lower sum of inlier residuals; degenerate samples, nearly collinear,
// are skipped), then refit on its inliers `refinements` times. Deterministic for a seed.
RigidFit RigidRansac(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                     const RigidRansacOptions& options, uint64_t seed);

}  // namespace grop::baselines
