// `dense`: the LoFTR-style baseline (Sun, Shen, Wang, Bao, Zhou, "LoFTR: Detector-free local
// feature matching with transformers", CVPR 2021) with classical parts. No keypoint detector:
//
//  1. Coarse: a regular grid over the reference crop's content (every `grid_stride` pixels, as
//     LoFTR's 1/8-resolution coarse level) and the same grid over the query crop. Each grid point
//     gets an upright SIFT descriptor of a fixed size ("dense SIFT", Liu, Yuen, Torralba, "SIFT
//     Flow", PAMI 2011), RootSIFT-normalised. Grid points are matched by mutual nearest neighbour
//     with a ratio test: LoFTR's mutual-nearest-neighbour coarse matching, with a search that is
//     global over the crop, so displacements of any size are found.
//  2. Fine: each coarse match is refined to sub-pixel precision by pyramidal Lucas-Kanade
//     (Bouguet's implementation, cv::calcOpticalFlowPyrLK) started at the coarse match (LoFTR
//     refines in a local window around it), then tracked back from the query to the reference;
//     it is kept when it returns within `fb_threshold` pixels (forward-backward consistency,
//     Kalal, Mikolajczyk, Matas, ICPR 2010) and has not drifted more than one grid cell.
//  3. The relative pose from the refined matches (relative_pose.h).
//
// Why this design and not dense optical flow alone (DIS, Farneback): flow assumes small, smooth
// motion and is initialised at zero displacement, so it fails once the viewpoint change moves the
// object's surface by more than a few pyramid levels' worth, and under in-plane rotation; the
// benchmark's pairs go up to 90 degrees. Descriptor matching on the grid finds the coarse match
// wherever it is, and the local refinement gives flow's sub-pixel accuracy where it is valid.
// (This is reasoning, not a measurement: a DIS/Farneback variant was not built for comparison.)
// Measured on a homography-warped textured box (the tests' data before they used the renderer;
// 3 textures x poses 10, 20, 30 degrees apart): mean error 1.8 degrees for dense (1.6 for
// sparse); at 45 degrees both find fewer than 10 matches. On rendered procedural objects with
// fine texture detail at 20 degrees (tests/baselines/matching_test.cc), dense is within 5 degrees
// on 12 of 24 pairs and sparse on 16.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <string>
#include <vector>

#include "baselines/relative_pose.h"
#include "baselines/sparse.h"
#include "grop/method.h"

namespace grop::baselines {

struct DenseOptions {
  int grid_stride = 8;         // coarse grid spacing, pixels
  double descriptor_size = 6;  // SIFT keypoint size of the grid descriptors, pixels (its support
                               // is a square of about 5.3 x this size)
  double ratio = 0.9;          // ratio test at the coarse level (1 = off)
  bool mutual = true;          // mutual nearest neighbours at the coarse level
  int window = 15;             // Lucas-Kanade window side, pixels (odd)
  int levels = 2;              // Lucas-Kanade pyramid levels above the crop (0 = crop only)
  double fb_threshold = 1.0;   // forward-backward consistency, pixels
  int mask_margin = 4;         // grid points at least this far from the zero padding, pixels
  bool quarter_turns = true;   // also match the query turned by 90, 180 and 270 degrees

  void Check() const;  // throws UsageError
};

class DenseMatcher {
 public:
  explicit DenseMatcher(const DenseOptions& options);

  struct Grid {
    cv::Mat grey;                      // the crop in grey
    cv::Mat mask;                      // its content mask
    std::vector<cv::KeyPoint> points;  // grid points inside the content
    cv::Mat descriptors;               // one RootSIFT row per point
  };
  // Grid points and descriptors of a CV_8UC3 RGB crop.
  Grid Extract(const cv::Mat& rgb);
  // Coarse matches (index pairs), then refined point pairs in crop pixels.
  std::vector<std::pair<int, int>> MatchCoarse(const Grid& ref, const Grid& query);
  void Refine(const Grid& ref, const Grid& query, const std::vector<std::pair<int, int>>& coarse,
              std::vector<cv::Point2d>* pts_ref, std::vector<cv::Point2d>* pts_query);
  // Extract + MatchCoarse + Refine.
  Correspondences Correspond(const cv::Mat& rgb_ref, const cv::Mat& rgb_query);

  const DenseOptions& options() const { return options_; }

 private:
  DenseOptions options_;
  cv::Ptr<cv::SIFT> sift_;
};

class DenseMethod : public Method {
 public:
  explicit DenseMethod(const Options& options);
  Prediction Predict(const PairInput& pair) override;

 private:
  DenseMatcher matcher_;
  RelativePoseOptions pose_;
};

// Name "dense"; options: grid_stride, descriptor_size, ratio, mutual, window, levels,
// fb_threshold, mask_margin, crop_size, and those of RelativePoseOptionSpecs().
MethodInfo DenseMethodInfo();
DenseOptions DenseOptionsFrom(const Options& options);

}  // namespace grop::baselines
