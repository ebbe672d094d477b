#include "baselines/xfeat_matching.h"

#include <torch/torch.h>

#include <chrono>
#include <opencv2/imgproc.hpp>

#include "baselines/image_mask.h"
#include "grop/error.h"
#include "grop/learn/tensor.h"
#include "grop/learn/trainer.h"
#include "nets/lighterglue.h"
#include "nets/xfeat.h"

namespace grop::baselines {
namespace {

// CV_8U mask (255 = valid) -> [H, W] bool (copied).
torch::Tensor MaskTensor(const cv::Mat& mask) {
  CV_Assert(mask.type() == CV_8U && mask.isContinuous());
  return torch::from_blob(mask.data, {mask.rows, mask.cols}, torch::kUInt8).gt(0).clone();
}

// The query's in-plane turns: turn k of n is a rotation of the image by k * 360 / n degrees
// clockwise about its centre ((w - 1) / 2, (h - 1) / 2). Quarter turns are exact pixel
// permutations (cv::rotate); others are resampled (bilinear for the image, nearest for the mask,
// zero outside, so the turned corners read as padding).
struct Turn {
  double deg = 0;
  cv::Matx23d A;   // turned-image pixel = A * (crop pixel, 1)
  cv::Matx23d Ai;  // crop pixel = Ai * (turned-image pixel, 1)
};

Turn MakeTurn(int k, int n, int w, int h) {
  Turn t;
  t.deg = 360.0 * k / n;
  // cv::getRotationMatrix2D turns counter-clockwise on screen for positive angles (y down).
  const cv::Mat A =
      cv::getRotationMatrix2D(cv::Point2f((w - 1) / 2.0f, (h - 1) / 2.0f), -t.deg, 1.0);
  cv::Mat Ai;
  cv::invertAffineTransform(A, Ai);
  t.A = cv::Matx23d(A);
  t.Ai = cv::Matx23d(Ai);
  return t;
}

cv::Mat Apply(const cv::Mat& m, const Turn& t, int interpolation) {
  cv::Mat out;
  const double q = t.deg / 90.0;
  if (q == std::round(q)) {  // exact permutations; a fresh Mat, never a view of the input
    const int k = static_cast<int>(q) % 4;
    if (k == 0) out = m.clone();
    if (k == 1) cv::rotate(m, out, cv::ROTATE_90_CLOCKWISE);
    if (k == 2) cv::rotate(m, out, cv::ROTATE_180);
    if (k == 3) cv::rotate(m, out, cv::ROTATE_90_COUNTERCLOCKWISE);
    return out;
  }
  cv::warpAffine(m, out, t.A, m.size(), interpolation, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

cv::Point2d Unturn(const cv::Point2d& p, const Turn& t) {
  return {t.Ai(0, 0) * p.x + t.Ai(0, 1) * p.y + t.Ai(0, 2),
          t.Ai(1, 0) * p.x + t.Ai(1, 1) * p.y + t.Ai(1, 2)};
}

std::vector<cv::Point2d> Points(const torch::Tensor& xy) {
  const torch::Tensor c = xy.to(torch::kFloat64).contiguous();
  const double* p = c.data_ptr<double>();
  std::vector<cv::Point2d> out(c.size(0));
  for (int64_t i = 0; i < c.size(0); ++i) out[i] = {p[2 * i], p[2 * i + 1]};
  return out;
}

}  // namespace

struct XFeatMatcher::Nets {
  nets::XFeat xfeat{nullptr};
  nets::LighterGlue lighterglue{nullptr};
  std::unique_ptr<DenseMatcher> lk;  // the dense baseline's Lucas-Kanade refinement
};

void XFeatMatchOptions::Check() const {
  auto fail = [](const std::string& m) { throw UsageError("xfeat matching: " + m); };
  if (mode != "lighterglue" && mode != "dense") fail("mode must be lighterglue or dense");
  if (mask_margin < 0) fail("mask_margin must be >= 0");
  if (turns < 1 || turns > 36) fail("turns must be in [1, 36]");
  if (threads < 0) fail("threads must be >= 0");
  if (top_k < 1 || dense_top_k < 1) fail("top_k must be >= 1");
  if (!(detection_threshold >= 0 && detection_threshold < 1))
    fail("detection_threshold must be in [0, 1)");
  if (nms_size < 1 || nms_size % 2 == 0) fail("nms_size must be odd");
  if (!(min_conf >= 0 && min_conf < 1)) fail("min_conf must be in [0, 1)");
  if (!(upscale >= 0.25 && upscale <= 4)) fail("upscale must be in [0.25, 4]");
  if (!(min_cossim >= -1 && min_cossim < 1)) fail("min_cossim must be in [-1, 1)");
  if (window < 3 || window % 2 == 0) fail("window must be odd and >= 3");
  if (levels < 0) fail("levels must be >= 0");
  if (!(fb_threshold > 0)) fail("fb_threshold must be > 0");
}

XFeatMatcher::XFeatMatcher(const XFeatMatchOptions& options)
    : options_(options), nets_(std::make_unique<Nets>()) {
  options_.Check();
  nets_->xfeat = nets::LoadXFeat(options_.xfeat_weights.empty() ? nets::XFeatDefaultPath()
                                                                : options_.xfeat_weights);
  if (options_.mode == "lighterglue")
    nets_->lighterglue =
        nets::LoadLighterGlue(options_.lighterglue_weights.empty() ? nets::LighterGlueDefaultPath()
                                                                   : options_.lighterglue_weights);
  if (options_.mode == "dense" && options_.lk_refine) {
    DenseOptions d;
    // The drift allowed from a coarse match (DenseMatcher::Refine) scales with the cell size.
    d.grid_stride = std::max(1, static_cast<int>(std::lround(8.0 / options_.upscale)));
    d.window = options_.window;
    d.levels = options_.levels;
    d.fb_threshold = options_.fb_threshold;
    d.quarter_turns = false;
    nets_->lk = std::make_unique<DenseMatcher>(d);
  }
}

XFeatMatcher::~XFeatMatcher() = default;

Correspondences XFeatMatcher::Correspond(const cv::Mat& rgb_ref, const cv::Mat& rgb_query) {
  torch::InferenceMode inference;
  const bool dense = options_.mode == "dense";
  const int turns = options_.turns;
  const int w = rgb_query.cols, h = rgb_query.rows;
  Correspondences c;
  auto t0 = std::chrono::steady_clock::now();
  // The network's input side: a multiple of 32 (its strides), the crop resized for dense mode.
  const double scale = dense ? options_.upscale : 1.0;
  auto side = [&](int n) {
    return std::max(32, static_cast<int>(std::lround(n * scale / 32.0)) * 32);
  };
  const int in_w = side(rgb_ref.cols), in_h = side(rgb_ref.rows);
  if (in_w != side(w) || in_h != side(h))
    throw std::invalid_argument("xfeat: the two crops differ in size");
  // Crops and their content masks: the reference, then the query's turns.
  std::vector<cv::Mat> images = {rgb_ref}, greys = {GreyFromRgb(rgb_ref)},
                       masks = {ContentMask(rgb_ref, options_.mask_margin)};
  const cv::Mat grey_q = GreyFromRgb(rgb_query),
                mask_q = ContentMask(rgb_query, options_.mask_margin);
  std::vector<Turn> turn(turns);
  for (int k = 0; k < turns; ++k) {
    turn[k] = MakeTurn(k, turns, w, h);
    images.push_back(Apply(rgb_query, turn[k], cv::INTER_LINEAR));
    greys.push_back(Apply(grey_q, turn[k], cv::INTER_LINEAR));
    masks.push_back(Apply(mask_q, turn[k], cv::INTER_NEAREST));
  }
  std::vector<torch::Tensor> batch, valid;
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat im = images[i], m = masks[i];
    if (im.cols != in_w || im.rows != in_h) {
      cv::resize(im, im, {in_w, in_h}, 0, 0, cv::INTER_LINEAR);
      cv::resize(m, m, {in_w, in_h}, 0, 0, cv::INTER_NEAREST);
    }
    batch.push_back(learn::RgbToUnitTensor(im.isContinuous() ? im : im.clone()));
    valid.push_back(MaskTensor(m.isContinuous() ? m : m.clone()));
  }
  const nets::XFeatOutput out = nets_->xfeat->forward(torch::stack(batch));
  // From network pixels back to crop pixels (centre convention).
  const double sx = static_cast<double>(rgb_ref.cols) / in_w,
               sy = static_cast<double>(rgb_ref.rows) / in_h;
  auto to_crop = [&](cv::Point2d p) {
    return cv::Point2d((p.x + 0.5) * sx - 0.5, (p.y + 0.5) * sy - 0.5);
  };

  nets::XFeatKeypointOptions ko;
  ko.top_k = options_.top_k;
  ko.threshold = options_.detection_threshold;
  ko.nms_size = options_.nms_size;
  ko.subpixel = options_.subpixel;
  auto features = [&](int64_t i) {
    return dense ? nets::ExtractDense(out, i, options_.dense_top_k, valid[i])
                 : nets::DetectAndCompute(out, i, ko, valid[i]);
  };
  const nets::XFeatKeypoints ref = features(0);
  c.features_ref = static_cast<int>(ref.xy.size(0));
  c.extract_s = SecondsSince(t0);
  for (int k = 0; k < turns; ++k) {
    t0 = std::chrono::steady_clock::now();
    const nets::XFeatKeypoints q = features(1 + k);
    c.extract_s += SecondsSince(t0);
    t0 = std::chrono::steady_clock::now();
    std::vector<std::pair<int, int>> matches;
    if (ref.xy.size(0) > 0 && q.xy.size(0) > 0) {
      torch::Tensor idx;
      if (dense) {
        // Mutual nearest neighbours of the cosine similarities (XFeat's batch_match).
        const torch::Tensor sim = ref.descriptors.matmul(q.descriptors.t());
        const auto [best12, m12] = sim.max(1);
        const torch::Tensor m21 = std::get<1>(sim.max(0));
        const torch::Tensor i0 = torch::arange(sim.size(0));
        const torch::Tensor keep =
            (m21.index_select(0, m12) == i0) & (best12 >= options_.min_cossim);
        idx = torch::stack({i0.index({keep}), m12.index({keep})}, 1);
      } else {
        // LighterGlue was trained on keypoints normalised as LightGlue does (nets/lighterglue.h).
        idx = nets_->lighterglue
                  ->Match(nets::NormalizeLighterGlueKeypoints(ref.xy, in_w, in_h),
                          nets::NormalizeLighterGlueKeypoints(q.xy, in_w, in_h), ref.descriptors,
                          q.descriptors, options_.min_conf)
                  .matches;
      }
      const torch::Tensor ic = idx.to(torch::kInt64).contiguous();
      const int64_t* pm = ic.data_ptr<int64_t>();
      for (int64_t m = 0; m < ic.size(0); ++m)
        matches.emplace_back(static_cast<int>(pm[2 * m]), static_cast<int>(pm[2 * m + 1]));
    }
    const std::vector<cv::Point2d> pr = Points(ref.xy), pq = Points(q.xy);
    std::vector<cv::Point2d> mr, mq;
    if (nets_->lk) {
      // Lucas-Kanade from each coarse match at crop resolution (dense.h's Refine).
      DenseMatcher::Grid gr, gq;
      gr.grey = greys[0];
      gr.mask = masks[0];
      gq.grey = greys[1 + k];
      gq.mask = masks[1 + k];
      for (const cv::Point2d& p : pr) gr.points.emplace_back(cv::Point2f(to_crop(p)), 1.f);
      for (const cv::Point2d& p : pq) gq.points.emplace_back(cv::Point2f(to_crop(p)), 1.f);
      nets_->lk->Refine(gr, gq, matches, &mr, &mq);
    } else {
      for (const auto& [i, j] : matches) {
        mr.push_back(to_crop(pr[i]));
        mq.push_back(to_crop(pq[j]));
      }
    }
    c.match_s += SecondsSince(t0);
    if (k > 0 && mq.size() <= c.query.size()) continue;
    for (cv::Point2d& p : mq) p = Unturn(p, turn[k]);
    c.ref = std::move(mr);
    c.query = std::move(mq);
    c.features_query = static_cast<int>(q.xy.size(0));
  }
  return c;
}

XFeatMatchOptions XFeatMatchOptionsFrom(const Options& o, const std::string& mode) {
  XFeatMatchOptions x;
  x.mode = mode;
  x.xfeat_weights = o.String("xfeat_weights");
  x.turns = static_cast<int>(o.Int("turns"));
  x.mask_margin = static_cast<int>(o.Int("mask_margin"));
  x.threads = static_cast<int>(o.Int("threads"));
  if (mode == "lighterglue") {
    x.lighterglue_weights = o.String("lighterglue_weights");
    x.top_k = static_cast<int>(o.Int("top_k"));
    x.detection_threshold = o.Double("detection_threshold");
    x.nms_size = static_cast<int>(o.Int("nms_size"));
    x.subpixel = o.Bool("subpixel");
    x.min_conf = o.Double("min_conf");
  } else {
    x.upscale = o.Double("upscale");
    x.dense_top_k = static_cast<int>(o.Int("top_k"));
    x.min_cossim = o.Double("min_cossim");
    x.lk_refine = o.Bool("refine_lk");
    x.window = static_cast<int>(o.Int("window"));
    x.levels = static_cast<int>(o.Int("levels"));
    x.fb_threshold = o.Double("fb_threshold");
  }
  x.Check();
  return x;
}

XFeatMatchMethod::XFeatMatchMethod(const Options& options, const std::string& mode)
    : name_(mode == "dense" ? "xfeat-dense" : "xfeat-lg"),
      matcher_([&] {
        const XFeatMatchOptions x = XFeatMatchOptionsFrom(options, mode);
        learn::SetMethodThreads(x.threads);
        return x;
      }()),
      pose_(RelativePoseOptionsFrom(options)) {}

Prediction XFeatMatchMethod::Predict(const PairInput& pair) {
  return PredictFromCorrespondences(matcher_, pose_, pair, name_.c_str(),
                                    name_ == "xfeat-dense" ? "cells" : "keypoints");
}

namespace {

std::vector<OptionSpec> CommonSpecs(const XFeatMatchOptions& d) {
  return {
      OptionSpec::String("xfeat_weights", "",
                         "XFeat ONNX file (empty: the shipped nets/weights/xfeat.onnx)"),
      OptionSpec::Int("turns", d.turns,
                      "match the query turned in-plane by k * 360 / turns degrees, k < turns, and "
                      "keep the turn with the most correspondences (1: upright only)",
                      1, 36),
      OptionSpec::Int("mask_margin", d.mask_margin,
                      "points at least this far from the crop's zero padding, pixels", 0, 64),
      OptionSpec::Int("threads", d.threads, "LibTorch threads per instance (0: every core)", 0,
                      256),
      OptionSpec::Int("crop_size", 256, "crop side, pixels", 64, 2048),
  };
}

// The XFeat network file a run reads (MethodInfo::input_files).
std::vector<std::pair<std::string, std::string>> XFeatInputFile(const Options& o) {
  const std::string x = o.String("xfeat_weights");
  return {{"xfeat", x.empty() ? nets::XFeatDefaultPath() : x}};
}

}  // namespace

MethodInfo XFeatLgMethodInfo() {
  const XFeatMatchOptions d;
  MethodInfo info;
  info.name = "xfeat-lg";
  info.description =
      "SuperGlue-style baseline with pretrained networks: XFeat keypoints and descriptors "
      "matched by LighterGlue, essential matrix (MAGSAC++)";
  info.options = CommonSpecs(d);
  for (auto s : std::vector<OptionSpec>{
           OptionSpec::String("lighterglue_weights", "",
                              "LighterGlue ONNX file (empty: the shipped "
                              "nets/weights/lighterglue_L3.onnx)"),
           OptionSpec::Int("top_k", d.top_k, "keypoints per crop (highest scores)", 1, 16384),
           OptionSpec::Double("detection_threshold", d.detection_threshold,
                              "XFeat heatmap threshold of a keypoint", 0, 0.999),
           OptionSpec::Int("nms_size", d.nms_size, "non-maximum suppression window, pixels (odd)",
                           1, 31),
           OptionSpec::Bool("subpixel", d.subpixel, "quadratic sub-pixel keypoint refinement"),
           OptionSpec::Double("min_conf", d.min_conf, "LighterGlue match confidence threshold", 0,
                              0.999),
       })
    info.options.push_back(std::move(s));
  for (auto& s : RelativePoseOptionSpecs(/*default_threshold_px=*/2.0))
    info.options.push_back(std::move(s));
  info.crop_size_option = "crop_size";
  info.input_files = [](const Options& o) {
    std::vector<std::pair<std::string, std::string>> files = XFeatInputFile(o);
    const std::string lg = o.String("lighterglue_weights");
    files.emplace_back("lighterglue", lg.empty() ? nets::LighterGlueDefaultPath() : lg);
    return files;
  };
  return info;
}

MethodInfo XFeatDenseMethodInfo() {
  const XFeatMatchOptions d;
  MethodInfo info;
  info.name = "xfeat-dense";
  info.description =
      "LoFTR-style baseline with a pretrained network: XFeat's semi-dense cells matched by mutual "
      "nearest neighbours, refined by Lucas-Kanade, essential matrix (MAGSAC++)";
  info.options = CommonSpecs(d);
  for (auto s : std::vector<OptionSpec>{
           OptionSpec::Double("upscale", d.upscale,
                              "crop resize before the network (one cell = 8 / upscale pixels)",
                              0.25, 4),
           OptionSpec::Int("top_k", d.dense_top_k, "cells per crop (most reliable)", 1, 65536),
           OptionSpec::Double("min_cossim", d.min_cossim,
                              "mutual nearest neighbours need at least this cosine", -1, 0.999),
           OptionSpec::Bool("refine_lk", d.lk_refine,
                            "refine each match by Lucas-Kanade with a forward-backward check"),
           OptionSpec::Int("window", d.window, "Lucas-Kanade window side, pixels (odd)", 3, 63),
           OptionSpec::Int("levels", d.levels, "Lucas-Kanade pyramid levels", 0, 8),
           OptionSpec::Double("fb_threshold", d.fb_threshold,
                              "forward-backward consistency threshold, pixels", 0.01, 32),
       })
    info.options.push_back(std::move(s));
  for (auto& s : RelativePoseOptionSpecs(/*default_threshold_px=*/1.0))
    info.options.push_back(std::move(s));
  info.crop_size_option = "crop_size";
  info.input_files = XFeatInputFile;
  return info;
}

}  // namespace grop::baselines
