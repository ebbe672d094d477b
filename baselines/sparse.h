// `sparse`: the SuperGlue-style baseline with classical features. Keypoints and descriptors on each
// crop (inside its content mask, image_mask.h), matched by mutual nearest neighbour with Lowe's
// ratio test, then the relative pose (relative_pose.h).
//
// Detectors and descriptors (all from OpenCV features2d; Debian's OpenCV has no xfeatures2d):
// - sift (default): Lowe, "Distinctive image features from scale-invariant keypoints", IJCV 2004.
// - rootsift: SIFT descriptors L1-normalised and square-rooted (Hellinger kernel), Arandjelovic &
//   Zisserman, "Three things everyone should know to improve object retrieval", CVPR 2012.
// - orb: Rublee et al., ICCV 2011 (binary, Hamming distance).
// - akaze: Alcantarilla et al., BMVC 2013 (nonlinear scale space, binary M-LDB descriptor).
// - kaze: Alcantarilla et al., ECCV 2012 (float descriptor).
// - brisk: Leutenegger et al., ICCV 2011 (binary).
//
// Matching: brute force (exact), or FLANN (randomised k-d trees for float descriptors, LSH for
// binary ones; Muja & Lowe, VISAPP 2009). A match (i, j) is kept when j is i's nearest neighbour
// and passes the ratio test d1 < ratio * d2; with `mutual`, i must also be j's nearest neighbour
// and pass the ratio test in that direction, which makes the matches symmetric in the two views.
#pragma once

#include <chrono>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <string>
#include <utility>
#include <vector>

#include "baselines/relative_pose.h"
#include "grop/method.h"

namespace grop::baselines {

struct SparseOptions {
  std::string detector = "sift";  // sift | rootsift | orb | akaze | kaze | brisk
  int features = 2000;            // at most this many keypoints per crop (strongest responses)
  double sift_contrast = 0.04;    // OpenCV's SIFT contrastThreshold (lower: more keypoints)
  std::string matcher = "bf";     // bf | flann
  double ratio = 0.8;             // Lowe's ratio test, d1 < ratio * d2; 1 disables it
  bool mutual = true;             // keep only mutual nearest neighbours
  int mask_margin = 2;            // pixels kept clear of the padding (image_mask.h)

  void Check() const;  // throws UsageError
};

// Correspondences between two crops, in crop pixels (centre convention), with timings.
struct Correspondences {
  std::vector<cv::Point2d> ref, query;
  int features_ref = 0, features_query = 0;  // keypoints (sparse) or grid points (dense)
  double extract_s = 0;  // feature extraction (detection and description), both crops
  double match_s = 0;    // matching (and refinement for dense)
};

// Wall-clock seconds since `t0`: the matchers' extract_s and match_s.
inline double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

class SparseMatcher {
 public:
  explicit SparseMatcher(const SparseOptions& options);

  struct Features {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;  // one row per keypoint
  };
  // Keypoints and descriptors of a CV_8UC3 RGB crop inside its content mask.
  Features Extract(const cv::Mat& rgb);
  // Index pairs (reference keypoint, query keypoint) of the kept matches.
  std::vector<std::pair<int, int>> Match(const Features& ref, const Features& query);
  // Extract + Match, as points.
  Correspondences Correspond(const cv::Mat& rgb_ref, const cv::Mat& rgb_query);

  const SparseOptions& options() const { return options_; }

 private:
  std::vector<std::vector<cv::DMatch>> Knn(const cv::Mat& from, const cv::Mat& to);
  SparseOptions options_;
  cv::Ptr<cv::Feature2D> feature_;
  int norm_ = cv::NORM_L2;
};

// The kept matches (i, j) of k-nearest-neighbour rows (k >= 2, from knnMatch): j = fwd[i]'s best
// and passes the ratio test; with `mutual`, also i = bwd[j]'s best and passes it. Shared by dense.
std::vector<std::pair<int, int>> MutualRatioMatches(const std::vector<std::vector<cv::DMatch>>& fwd,
                                                    const std::vector<std::vector<cv::DMatch>>& bwd,
                                                    double ratio, bool mutual);

// RootSIFT in place (CV_32F rows): L1-normalise, then square root, so that L2 distances compare
// descriptors with the Hellinger kernel (Arandjelovic & Zisserman 2012).
void RootSift(cv::Mat& descriptors);

class SparseMethod : public Method {
 public:
  explicit SparseMethod(const Options& options);
  Prediction Predict(const PairInput& pair) override;

 private:
  SparseMatcher matcher_;
  RelativePoseOptions pose_;
};

// Name "sparse"; options: detector, features, sift_contrast, matcher, ratio, mutual, mask_margin,
// crop_size, and those of RelativePoseOptionSpecs().
MethodInfo SparseMethodInfo();
SparseOptions SparseOptionsFrom(const Options& options);

}  // namespace grop::baselines
