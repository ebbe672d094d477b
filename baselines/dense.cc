#include "baselines/dense.h"

#include <chrono>
#include <cmath>
#include <opencv2/video/tracking.hpp>

#include "baselines/image_mask.h"
#include "grop/error.h"

namespace grop::baselines {

void DenseOptions::Check() const {
  auto bad = [](const std::string& m) { throw UsageError("dense: " + m); };
  if (grid_stride < 1) bad("grid_stride must be >= 1 pixel");
  if (!(descriptor_size > 0)) bad("descriptor_size must be > 0 pixels");
  if (!(ratio > 0 && ratio <= 1)) bad("ratio must be in (0, 1]");
  if (window < 3 || window % 2 == 0) bad("window must be odd and >= 3 pixels");
  if (levels < 0 || levels > 8) bad("levels must be in [0, 8]");
  if (!(fb_threshold > 0)) bad("fb_threshold must be > 0 pixels");
  if (mask_margin < 0) bad("mask_margin must be >= 0");
}

DenseMatcher::DenseMatcher(const DenseOptions& o) : options_(o), sift_(cv::SIFT::create()) {
  options_.Check();
}

DenseMatcher::Grid DenseMatcher::Extract(const cv::Mat& rgb) {
  Grid g;
  g.grey = GreyFromRgb(rgb);
  g.mask = ContentMask(rgb, options_.mask_margin);
  const int s = options_.grid_stride;
  for (int y = s / 2; y < g.grey.rows; y += s) {
    const uint8_t* m = g.mask.ptr<uint8_t>(y);
    for (int x = s / 2; x < g.grey.cols; x += s)
      if (m[x]) g.points.emplace_back(cv::Point2f(x, y), options_.descriptor_size, 0.f);
  }
  if (g.points.empty()) return g;
  // Octave 0, layer 0 of OpenCV's SIFT pyramid (KeyPoint::octave = 0): the crop at its own
  // resolution, blurred to sigma 1.6; angle 0 = upright descriptors.
  sift_->compute(g.grey, g.points, g.descriptors);
  if (g.descriptors.empty()) {
    g.points.clear();
    return g;
  }
  RootSift(g.descriptors);
  return g;
}

std::vector<std::pair<int, int>> DenseMatcher::MatchCoarse(const Grid& ref, const Grid& query) {
  if (ref.points.size() < 2 || query.points.size() < 2) return {};
  cv::BFMatcher bf(cv::NORM_L2, false);
  std::vector<std::vector<cv::DMatch>> fwd, bwd;
  bf.knnMatch(ref.descriptors, query.descriptors, fwd, 2);
  if (options_.mutual) bf.knnMatch(query.descriptors, ref.descriptors, bwd, 2);
  return MutualRatioMatches(fwd, bwd, options_.ratio, options_.mutual);
}

void DenseMatcher::Refine(const Grid& ref, const Grid& query,
                          const std::vector<std::pair<int, int>>& coarse,
                          std::vector<cv::Point2d>* pts_ref, std::vector<cv::Point2d>* pts_query) {
  pts_ref->clear();
  pts_query->clear();
  if (coarse.empty()) return;
  std::vector<cv::Point2f> p_ref, p_q, p_back;
  for (const auto& [i, j] : coarse) {
    p_ref.push_back(ref.points[i].pt);
    p_q.push_back(query.points[j].pt);
  }
  const std::vector<cv::Point2f> p_q_coarse = p_q;
  p_back = p_ref;
  const cv::Size win(options_.window, options_.window);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  std::vector<uint8_t> st_f, st_b;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(ref.grey, query.grey, p_ref, p_q, st_f, err, win, options_.levels, term,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  cv::calcOpticalFlowPyrLK(query.grey, ref.grey, p_q, p_back, st_b, err, win, options_.levels, term,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  const double fb2 = options_.fb_threshold * options_.fb_threshold;
  const double drift2 = 2.0 * options_.grid_stride * options_.grid_stride;
  auto inside = [&](const cv::Point2f& p) {
    const int x = cvRound(p.x), y = cvRound(p.y);
    return x >= 0 && y >= 0 && x < query.mask.cols && y < query.mask.rows &&
           query.mask.at<uint8_t>(y, x) != 0;
  };
  for (size_t k = 0; k < p_ref.size(); ++k) {
    if (!st_f[k] || !st_b[k]) continue;
    const cv::Point2f fb = p_back[k] - p_ref[k], drift = p_q[k] - p_q_coarse[k];
    if (fb.dot(fb) > fb2 || drift.dot(drift) > drift2 || !inside(p_q[k])) continue;
    pts_ref->emplace_back(p_ref[k].x, p_ref[k].y);
    pts_query->emplace_back(p_q[k].x, p_q[k].y);
  }
}

Correspondences DenseMatcher::Correspond(const cv::Mat& rgb_ref, const cv::Mat& rgb_query) {
  Correspondences c;
  auto t0 = std::chrono::steady_clock::now();
  const Grid gr = Extract(rgb_ref);
  c.extract_s = SecondsSince(t0);
  c.features_ref = static_cast<int>(gr.points.size());
  // The grid descriptors are upright, so a query turned in-plane by more than about 45 degrees
  // against the reference matches little. With quarter_turns the query is also matched turned
  // by 90, 180 and 270 degrees (exact pixel permutations, cv::rotate) and the turn with the
  // most verified correspondences is kept; its query points are mapped back to the query crop's
  // own pixels, so the pose is estimated with the crop's intrinsics unchanged.
  const int turns = options_.quarter_turns ? 4 : 1;
  const int w = rgb_query.cols, h = rgb_query.rows;
  for (int k = 0; k < turns; ++k) {
    // A fresh Mat for each turn: rotating into a header that shares the input's buffer would
    // turn the caller's crop in place.
    cv::Mat turned;
    if (k == 0) turned = rgb_query;
    if (k == 1) cv::rotate(rgb_query, turned, cv::ROTATE_90_CLOCKWISE);
    if (k == 2) cv::rotate(rgb_query, turned, cv::ROTATE_180);
    if (k == 3) cv::rotate(rgb_query, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
    t0 = std::chrono::steady_clock::now();
    const Grid gq = Extract(turned);
    c.extract_s += SecondsSince(t0);
    t0 = std::chrono::steady_clock::now();
    std::vector<cv::Point2d> ref, query;
    Refine(gr, gq, MatchCoarse(gr, gq), &ref, &query);
    c.match_s += SecondsSince(t0);
    if (k > 0 && query.size() <= c.query.size()) continue;
    for (cv::Point2d& q : query) {  // turned-crop pixel -> query-crop pixel
      const cv::Point2d t = q;
      if (k == 1) q = {t.y, h - 1 - t.x};          // inverse of (x, y) -> (h-1-y, x)
      if (k == 2) q = {w - 1 - t.x, h - 1 - t.y};  // its own inverse
      if (k == 3) q = {w - 1 - t.y, t.x};          // inverse of (x, y) -> (y, w-1-x)
    }
    c.ref = std::move(ref);
    c.query = std::move(query);
    c.features_query = static_cast<int>(gq.points.size());
  }
  return c;
}

DenseOptions DenseOptionsFrom(const Options& options) {
  DenseOptions o;
  o.grid_stride = static_cast<int>(options.Int("grid_stride"));
  o.descriptor_size = options.Double("descriptor_size");
  o.ratio = options.Double("ratio");
  o.mutual = options.Bool("mutual");
  o.window = static_cast<int>(options.Int("window"));
  o.levels = static_cast<int>(options.Int("levels"));
  o.fb_threshold = options.Double("fb_threshold");
  o.mask_margin = static_cast<int>(options.Int("mask_margin"));
  o.quarter_turns = options.Bool("quarter_turns");
  o.Check();
  return o;
}

DenseMethod::DenseMethod(const Options& options)
    : matcher_(DenseOptionsFrom(options)), pose_(RelativePoseOptionsFrom(options)) {}

Prediction DenseMethod::Predict(const PairInput& pair) {
  return PredictFromCorrespondences(matcher_, pose_, pair, "dense", "grid points");
}

MethodInfo DenseMethodInfo() {
  const DenseOptions d;
  MethodInfo info;
  info.name = "dense";
  info.description =
      "LoFTR-style detector-free baseline: dense SIFT grid matched by mutual nearest neighbours, "
      "refined by Lucas-Kanade with a forward-backward check, essential matrix (MAGSAC++)";
  info.options = {
      OptionSpec::Int("grid_stride", d.grid_stride, "coarse grid spacing, pixels", 2, 64),
      OptionSpec::Double("descriptor_size", d.descriptor_size,
                         "SIFT keypoint size of the grid descriptors, pixels", 1, 64),
      OptionSpec::Double("ratio", d.ratio, "coarse ratio test d1 < ratio d2 (1 = off)", 0.05, 1),
      OptionSpec::Bool("mutual", d.mutual, "coarse mutual nearest neighbours"),
      OptionSpec::Int("window", d.window, "Lucas-Kanade window side, pixels (odd)", 3, 63),
      OptionSpec::Int("levels", d.levels, "Lucas-Kanade pyramid levels above the crop", 0, 8),
      OptionSpec::Double("fb_threshold", d.fb_threshold,
                         "forward-backward consistency threshold, pixels", 0.01, 32),
      OptionSpec::Int("mask_margin", d.mask_margin,
                      "grid points at least this far from the crop's zero padding, pixels", 0, 64),
      OptionSpec::Bool("quarter_turns", d.quarter_turns,
                       "also match the query turned by 90, 180, 270 degrees; keep the turn with "
                       "the most correspondences (in-plane rotation)"),
      OptionSpec::Int("crop_size", 256, "crop side, pixels", 64, 2048),
  };
  for (auto& s : RelativePoseOptionSpecs(/*default_threshold_px=*/1.0))
    info.options.push_back(std::move(s));
  info.crop_size_option = "crop_size";
  return info;
}

}  // namespace grop::baselines
