#include "baselines/sparse.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/flann.hpp>

#include "baselines/image_mask.h"
#include "grop/error.h"

namespace grop::baselines {

namespace {

const std::vector<std::string> kDetectors = {"sift", "rootsift", "orb", "akaze", "kaze", "brisk"};

}  // namespace

void RootSift(cv::Mat& d) {
  for (int i = 0; i < d.rows; ++i) {
    float* row = d.ptr<float>(i);
    double l1 = 1e-12;
    for (int j = 0; j < d.cols; ++j) l1 += std::abs(row[j]);
    for (int j = 0; j < d.cols; ++j) row[j] = static_cast<float>(std::sqrt(std::abs(row[j]) / l1));
  }
}

void SparseOptions::Check() const {
  auto bad = [](const std::string& m) { throw UsageError("sparse: " + m); };
  if (std::find(kDetectors.begin(), kDetectors.end(), detector) == kDetectors.end())
    bad("unknown detector '" + detector + "'");
  if (matcher != "bf" && matcher != "flann") bad("matcher must be bf or flann");
  if (features < 8) bad("features must be >= 8");
  if (!(ratio > 0 && ratio <= 1)) bad("ratio must be in (0, 1]");
  if (!(sift_contrast > 0)) bad("sift_contrast must be > 0");
  if (mask_margin < 0) bad("mask_margin must be >= 0");
}

SparseMatcher::SparseMatcher(const SparseOptions& o) : options_(o) {
  options_.Check();
  const std::string& d = o.detector;
  if (d == "sift" || d == "rootsift") {
    feature_ = cv::SIFT::create(o.features, 3, o.sift_contrast);
    norm_ = cv::NORM_L2;
  } else if (d == "orb") {
    feature_ = cv::ORB::create(o.features);
    norm_ = cv::NORM_HAMMING;
  } else if (d == "akaze") {
    feature_ = cv::AKAZE::create();
    norm_ = cv::NORM_HAMMING;
  } else if (d == "kaze") {
    feature_ = cv::KAZE::create();
    norm_ = cv::NORM_L2;
  } else {  // brisk
    feature_ = cv::BRISK::create();
    norm_ = cv::NORM_HAMMING;
  }
}

SparseMatcher::Features SparseMatcher::Extract(const cv::Mat& rgb) {
  Features f;
  const cv::Mat grey = GreyFromRgb(rgb);
  const cv::Mat mask = ContentMask(rgb, options_.mask_margin);
  if (cv::countNonZero(mask) == 0) return f;
  const std::string& d = options_.detector;
  if (d == "sift" || d == "rootsift" || d == "orb") {
    // These cap the count themselves (strongest responses).
    feature_->detectAndCompute(grey, mask, f.keypoints, f.descriptors);
  } else {
    feature_->detect(grey, f.keypoints, mask);
    cv::KeyPointsFilter::retainBest(f.keypoints, options_.features);
    if (!f.keypoints.empty()) feature_->compute(grey, f.keypoints, f.descriptors);
  }
  if (f.descriptors.empty()) f.keypoints.clear();
  if (d == "rootsift" && !f.descriptors.empty()) RootSift(f.descriptors);
  return f;
}

std::vector<std::vector<cv::DMatch>> SparseMatcher::Knn(const cv::Mat& from, const cv::Mat& to) {
  std::vector<std::vector<cv::DMatch>> knn;
  if (options_.matcher == "flann") {
    cv::Ptr<cv::DescriptorMatcher> m;
    if (norm_ == cv::NORM_HAMMING)
      m = cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::LshIndexParams>(6, 12, 1));
    else
      m = cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::KDTreeIndexParams>(4),
                                             cv::makePtr<cv::flann::SearchParams>(64));
    m->knnMatch(from, to, knn, 2);
  } else {
    cv::BFMatcher(norm_, false).knnMatch(from, to, knn, 2);
  }
  return knn;
}

std::vector<std::pair<int, int>> MutualRatioMatches(const std::vector<std::vector<cv::DMatch>>& fwd,
                                                    const std::vector<std::vector<cv::DMatch>>& bwd,
                                                    double ratio, bool mutual) {
  // Best match of a knn row when it passes the ratio test, else -1.
  auto best = [ratio](const std::vector<cv::DMatch>& row) {
    if (row.empty()) return -1;
    if (ratio < 1 && (row.size() < 2 || !(row[0].distance < ratio * row[1].distance))) return -1;
    return row[0].trainIdx;
  };
  std::vector<std::pair<int, int>> out;
  for (size_t i = 0; i < fwd.size(); ++i) {
    const int j = best(fwd[i]);
    if (j < 0) continue;
    if (mutual && (j >= static_cast<int>(bwd.size()) || best(bwd[j]) != static_cast<int>(i)))
      continue;
    out.emplace_back(static_cast<int>(i), j);
  }
  return out;
}

std::vector<std::pair<int, int>> SparseMatcher::Match(const Features& ref, const Features& query) {
  if (ref.keypoints.size() < 2 || query.keypoints.size() < 2) return {};
  const auto fwd = Knn(ref.descriptors, query.descriptors);
  std::vector<std::vector<cv::DMatch>> bwd;
  if (options_.mutual) bwd = Knn(query.descriptors, ref.descriptors);
  return MutualRatioMatches(fwd, bwd, options_.ratio, options_.mutual);
}

Correspondences SparseMatcher::Correspond(const cv::Mat& rgb_ref, const cv::Mat& rgb_query) {
  Correspondences c;
  auto t0 = std::chrono::steady_clock::now();
  const Features fr = Extract(rgb_ref), fq = Extract(rgb_query);
  c.extract_s = SecondsSince(t0);
  c.features_ref = static_cast<int>(fr.keypoints.size());
  c.features_query = static_cast<int>(fq.keypoints.size());
  t0 = std::chrono::steady_clock::now();
  for (const auto& [i, j] : Match(fr, fq)) {
    c.ref.emplace_back(fr.keypoints[i].pt.x, fr.keypoints[i].pt.y);
    c.query.emplace_back(fq.keypoints[j].pt.x, fq.keypoints[j].pt.y);
  }
  c.match_s = SecondsSince(t0);
  return c;
}

SparseOptions SparseOptionsFrom(const Options& options) {
  SparseOptions o;
  o.detector = options.String("detector");
  o.features = static_cast<int>(options.Int("features"));
  o.sift_contrast = options.Double("sift_contrast");
  o.matcher = options.String("matcher");
  o.ratio = options.Double("ratio");
  o.mutual = options.Bool("mutual");
  o.mask_margin = static_cast<int>(options.Int("mask_margin"));
  o.Check();
  return o;
}

SparseMethod::SparseMethod(const Options& options)
    : matcher_(SparseOptionsFrom(options)), pose_(RelativePoseOptionsFrom(options)) {}

Prediction SparseMethod::Predict(const PairInput& pair) {
  return PredictFromCorrespondences(matcher_, pose_, pair, "sparse", "keypoints");
}

MethodInfo SparseMethodInfo() {
  const SparseOptions d;
  MethodInfo info;
  info.name = "sparse";
  info.description =
      "SuperGlue-style baseline with classical features: keypoints + descriptors, mutual nearest "
      "neighbours with Lowe's ratio test, essential matrix (MAGSAC++), cheirality check";
  info.options = {
      OptionSpec::String("detector", d.detector, "keypoint detector and descriptor", kDetectors),
      OptionSpec::Int("features", d.features, "maximum keypoints per crop", 8, 100000),
      OptionSpec::Double("sift_contrast", d.sift_contrast,
                         "SIFT contrast threshold (sift, rootsift), grey levels / 255", 1e-4, 1),
      OptionSpec::String("matcher", d.matcher,
                         "nearest-neighbour search: bf (exact) or flann (k-d trees / LSH)",
                         {"bf", "flann"}),
      OptionSpec::Double("ratio", d.ratio, "Lowe's ratio test d1 < ratio d2 (1 = off)", 0.05, 1),
      OptionSpec::Bool("mutual", d.mutual, "keep only mutual nearest neighbours (cross-check)"),
      OptionSpec::Int("mask_margin", d.mask_margin,
                      "keypoints at least this far from the crop's zero padding, pixels", 0, 64),
      OptionSpec::Int("crop_size", 256, "crop side, pixels", 64, 2048),
  };
  for (auto& s : RelativePoseOptionSpecs(/*default_threshold_px=*/2.0))
    info.options.push_back(std::move(s));
  info.crop_size_option = "crop_size";
  return info;
}

}  // namespace grop::baselines
