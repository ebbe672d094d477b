// Relative rotation of two calibrated views from 2D-2D correspondences: the geometry shared by the
// feature-matching baselines (sparse.h, dense.h).
//
// The pipeline is the one the paper's SuperGlue/LoFTR baselines use (SuperGlue's
// `models/utils.py: estimate_pose`, Sarlin et al., CVPR 2020; PROTOCOL.md, "Feature-matching
// baselines"): an essential matrix estimated robustly from the matches with each crop's
// intrinsics, decomposed, and disambiguated by the cheirality check (the four (R, t) candidates
// of Hartley & Zisserman, "Multiple View Geometry", 2nd ed., Sec. 9.6.2; cv::recoverPose).
//
// Conventions (rotation.h, crop.h):
// - Pixel points use the centre convention of K: pixel column i has its centre at u = i, as
//   OpenCV's keypoints do.
// - The returned R maps reference-camera coordinates to query-camera coordinates:
//   x_query = R x_reference + t. For an object with x_view = R_view X + t_view this is
//   R = R_query * R_reference^T, GROP's "query from reference" rotation. t has unit norm (the
//   scale is not observable).
// - The essential matrix satisfies y_query^T E y_reference = 0 for normalised points
//   y = K^-1 (u, v, 1)^T.
//
// Robust estimators:
// - USAC variants (`magsac`, the default: MAGSAC++, Barath, Noskova, Ivashechkin, Matas, "MAGSAC++,
//   a fast, reliable and accurate robust estimator", CVPR 2020; `usac-default`, `usac-accurate`)
//   get pixel points and both K: OpenCV's USAC calibrates the points and converts the pixel
//   threshold (and MAGSAC's maximum threshold) by the mean focal length itself. Their random
//   state is derived from the seed, so a pair's result never depends on the order of work.
// - `ransac` and `lmeds` (cv::findEssentialMat with the 5-point solver of Nister, PAMI 2004) get
//   normalised points and the threshold divided by the mean focal length of the two views, as
//   SuperGlue does; cv::theRNG() is reseeded from the seed before the call.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grop/method.h"
#include "grop/rotation.h"

namespace grop::baselines {

struct RelativePoseOptions {
  std::string estimator = "magsac";  // magsac | usac-default | usac-accurate | ransac | lmeds
  double threshold_px = 1.0;         // inlier threshold, pixels (Sampson distance for USAC)
  double confidence = 0.9999;        // RANSAC confidence, in (0, 1)
  int max_iterations = 10000;        // robust estimator iterations (ignored by lmeds)
  int min_inliers = 15;              // fewer matches, E inliers or cheirality inliers: fallback
  uint64_t seed = 0;                 // random state of the estimator (mixed with the pair id)
  bool refine = true;                // polish (R, t) on the inliers (RefineRelativePose)
  bool second_opinion = true;        // see EstimateRelativePose
  // The fallback's answer: false, the identity (as PROTOCOL.md); true, the identity read through
  // the crops' virtual cameras (grop/virtual_camera.h: "the object looks the same in both crops",
  // in the cameras' frame). A matched answer is the cameras' rotation either way (the crops'
  // intrinsics carry their offsets), so only the fallback changes.
  bool virtual_camera = false;

  // Throws UsageError naming the field.
  void Check() const;
};

struct RelativePoseResult {
  bool ok = false;            // false: too few matches/inliers or a degenerate estimate
  std::string reason;         // why not ok, with the counts
  Mat3 R = Mat3::Identity();  // query from reference (identity when !ok)
  Vec3 t = Vec3::Zero();      // reference-to-query translation direction, unit norm
  int num_matches = 0;        // correspondences given
  int num_inliers = 0;        // inliers of the essential matrix that also pass the cheirality test
  std::vector<uint8_t> inlier_mask;  // per correspondence, 1 for the counted inliers
};

// Estimates the relative pose from correspondences pts_ref[i] <-> pts_query[i] (pixels of the
// reference and query crops, whose intrinsics are K_ref and K_query). `seed_key` (for example the
// pair id) is mixed with options.seed into the estimator's random state. Never throws for bad
// data: too few matches, no essential matrix, too few inliers and non-finite estimates give
// ok = false with the reason.
//
// Steps: the robust estimator's E (every stacked solution tried); cv::recoverPose picks the
// (R, t) decomposition that the most inliers see in front of both cameras; the inliers are then
// recounted by one test for every estimator (Sampson distance below the threshold and positive
// depths); with `refine`, two rounds of RefineRelativePose, recounting after each. OpenCV's
// estimators score hypotheses by epipolar inliers alone, and on near-planar point sets a
// spurious 5-point solution can fit as well as the true one (only cheirality separates them);
// with `second_opinion`, when under 80% of the estimator's inliers pass the cheirality test the
// other family (ransac for USAC, magsac otherwise) is run too and the pose with more inliers
// kept. Inliers at fewer than min_inliers distinct points are a degenerate set (fallback).
RelativePoseResult EstimateRelativePose(const std::vector<cv::Point2d>& pts_ref,
                                        const std::vector<cv::Point2d>& pts_query,
                                        const Mat3& K_ref, const Mat3& K_query,
                                        const RelativePoseOptions& options,
                                        const std::string& seed_key = "");

// Non-linear refinement of (R, t) on the inliers, as PoseLib's refine_relpose and COLMAP's
// RefineRelativePose do after RANSAC: Levenberg-Marquardt on the Sampson error of the normalised
// points (Hartley & Zisserman, Sec. 11.4.3) with a Cauchy loss of scale `loss_scale` (normalised
// units), R updated on SO(3) and t on the unit sphere. OpenCV's USAC estimates in single
// precision and its RANSAC does not polish; this brings exact data to machine precision and
// noisy data to the maximum-likelihood neighbourhood. Returns the iterations run (0: fewer than
// 5 inliers, nothing done).
int RefineRelativePose(const std::vector<cv::Point2d>& y_ref,
                       const std::vector<cv::Point2d>& y_query, const std::vector<uint8_t>& inliers,
                       double loss_scale, Mat3* R, Vec3* t);

// Signed Sampson distance of y_query^T E y_ref = 0 (normalised coordinates).
double SampsonError(const Mat3& E, const cv::Point2d& y_ref, const cv::Point2d& y_query);

// y = K^-1 (u, v, 1)^T, dehomogenised.
std::vector<cv::Point2d> NormalisePoints(const std::vector<cv::Point2d>& pts, const Mat3& K);

// The options above as declared method options (names: estimator, threshold, confidence,
// max_iterations, min_inliers, refine, second_opinion, seed, virtual_camera), shared by `sparse`
// and `dense`, and reading them back. `default_threshold_px` is the method's default inlier
// threshold: `sparse` uses 2 px (keypoint localisation on 256-pixel crops is about a pixel),
// `dense` 1 px (its matches are refined to sub-pixel precision); measured on a homography-warped
// textured box at 10-30 degrees (the tests' data before the renderer): 1 px gave sparse a mean
// error of 7.9 degrees against 1.6 with 2 px, and dense 1.8 against 2.1.
std::vector<OptionSpec> RelativePoseOptionSpecs(double default_threshold_px = 1.0);
RelativePoseOptions RelativePoseOptionsFrom(const Options& options);

// A method's prediction from a relative-pose result: the rotation with status ok and the inlier
// count as score, or the fallback (RelativePoseOptions::virtual_camera) with status fallback and
// the reason.
Prediction PredictionFrom(const RelativePoseResult& result, const RelativePoseOptions& options,
                          const PairInput& pair);

// The whole prediction of a correspondence method (`sparse`, `dense`): the matcher's
// correspondences, the relative pose from them, the fallback reason completed with the feature
// counts (`what`: "keypoints", "grid points"), and any exception as an error row naming `method`.
template <typename Matcher>
Prediction PredictFromCorrespondences(Matcher& matcher, const RelativePoseOptions& pose,
                                      const PairInput& pair, const char* method, const char* what) {
  try {
    const auto c = matcher.Correspond(pair.reference.crop, pair.query.crop);
    const RelativePoseResult r = EstimateRelativePose(c.ref, c.query, pair.reference.K_crop,
                                                      pair.query.K_crop, pose, pair.pair_id);
    Prediction p = PredictionFrom(r, pose, pair);
    if (!r.ok)
      p.message += std::string("; ") + what + " " + std::to_string(c.features_ref) +
                   " (reference), " + std::to_string(c.features_query) + " (query)";
    return p;
  } catch (const std::exception& e) {
    Prediction p;
    p.status = Status::kError;
    p.message = std::string(method) + ": " + e.what();
    return p;
  }
}

}  // namespace grop::baselines
