#include "baselines/zsp.h"

#include <torch/torch.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "grop/error.h"
#include "grop/learn/tensor.h"
#include "grop/learn/trainer.h"
#include "grop/random.h"
#include "nets/xfeat.h"

namespace grop::baselines {

namespace {

// A quarter turn k (0-3) clockwise on screen, as cv::rotate does it.
cv::Mat QuarterTurn(const cv::Mat& m, int k) {
  cv::Mat out;
  switch (k & 3) {
    case 0:
      out = m.clone();
      break;
    case 1:
      cv::rotate(m, out, cv::ROTATE_90_CLOCKWISE);
      break;
    case 2:
      cv::rotate(m, out, cv::ROTATE_180);
      break;
    default:
      cv::rotate(m, out, cv::ROTATE_90_COUNTERCLOCKWISE);
  }
  return out;
}

// A point of the image turned by k back to the original w x h image's pixels (centre convention).
cv::Point2d QuarterUnturn(const cv::Point2d& p, int k, int w, int h) {
  switch (k & 3) {
    case 0:
      return p;
    case 1:  // (x, y) -> (h - 1 - y, x)
      return {p.y, h - 1 - p.x};
    case 2:
      return {w - 1 - p.x, h - 1 - p.y};
    default:  // (x, y) -> (y, w - 1 - x)
      return {w - 1 - p.y, p.x};
  }
}

// Where ZSP looks: the mask where given (and wanted), else the non-zero depth. CV_8U, 255 = in.
cv::Mat Support(const ViewInput& v, bool use_masks) {
  if (use_masks && !v.mask.empty()) return v.mask > 0;
  return v.depth > 0;
}

struct Candidate {
  int turn = 0;
  int matches = 0, lifted = 0;
  RigidFit fit;
};

bool Better(const Candidate& a, const Candidate& b) {
  if (a.fit.ok != b.fit.ok) return a.fit.ok;
  if (a.fit.inliers != b.fit.inliers) return a.fit.inliers > b.fit.inliers;
  return a.fit.rms_residual < b.fit.rms_residual;
}

}  // namespace

struct ZspMethod::Net {
  nets::XFeat xfeat{nullptr};
};

void ZspOptions::Check() const {
  auto fail = [](const std::string& m) { throw UsageError("zsp: " + m); };
  if (!(upscale >= 0.25 && upscale <= 4)) fail("upscale must be in [0.25, 4]");
  if (top_k < 3) fail("top_k must be >= 3");
  if (turns != 1 && turns != 2 && turns != 4) fail("turns must be 1, 2 or 4");
  if (threads < 0) fail("threads must be >= 0");
  ransac.Check();
}

ZspMethod::ZspMethod(const ZspOptions& options) : options_(options), net_(std::make_unique<Net>()) {
  options_.Check();
  learn::SetMethodThreads(options_.threads);
  net_->xfeat = nets::LoadXFeat(options_.xfeat_weights.empty() ? nets::XFeatDefaultPath()
                                                               : options_.xfeat_weights);
}

ZspMethod::~ZspMethod() = default;

Prediction ZspMethod::Predict(const PairInput& pair) {
  Prediction p;
  p.status = Status::kFallback;
  const ViewInput &ref = pair.reference, &qry = pair.query;
  if (ref.depth.empty() || qry.depth.empty()) {
    p.message =
        std::string("no depth for the ") +
        (ref.depth.empty() ? (qry.depth.empty() ? "reference and query views" : "reference view")
                           : "query view") +
        " (the list names none: make it with --depth, docs/depth.md); identity";
    return p;
  }
  if (ref.crop.size() != qry.crop.size() || ref.depth.size() != ref.crop.size() ||
      qry.depth.size() != qry.crop.size())
    throw std::invalid_argument("zsp: crops and depth crops differ in size");
  torch::InferenceMode inference;
  const int w = ref.crop.cols, h = ref.crop.rows;
  const int in_w = std::max(32, static_cast<int>(std::lround(w * options_.upscale / 32.0)) * 32);
  const int in_h = std::max(32, static_cast<int>(std::lround(h * options_.upscale / 32.0)) * 32);
  const int step = 4 / options_.turns;  // quarter turns between the tried turns
  std::vector<cv::Mat> images = {ref.crop}, support = {Support(ref, options_.use_masks)};
  const cv::Mat q_support = Support(qry, options_.use_masks);
  std::vector<int> turn_of = {0};
  for (int k = 0; k < 4; k += step) {
    images.push_back(QuarterTurn(qry.crop, k));
    support.push_back(QuarterTurn(q_support, k));
    turn_of.push_back(k);
  }
  std::vector<torch::Tensor> batch;
  for (const cv::Mat& im : images) {
    cv::Mat r = im;
    if (im.cols != in_w || im.rows != in_h) cv::resize(im, r, {in_w, in_h}, 0, 0, cv::INTER_LINEAR);
    batch.push_back(learn::RgbToUnitTensor(r));
  }
  const torch::Tensor desc = torch::nn::functional::normalize(
      net_->xfeat->Descriptors(torch::stack(batch)),
      torch::nn::functional::NormalizeFuncOptions().dim(1));        // [B, 64, H/8, W/8]
  const torch::Tensor d = desc.permute({0, 2, 3, 1}).contiguous();  // [B, h, w, 64]
  const int gh = static_cast<int>(d.size(1)), gw = static_cast<int>(d.size(2)),
            dim = static_cast<int>(d.size(3));
  const double sx = static_cast<double>(w) / in_w, sy = static_cast<double>(h) / in_h;

  // The descriptors of image b's cells on its support, at the cell centres in that (turned)
  // image's crop pixels.
  auto cells = [&](int b) {
    DescriptorSet s;
    const float* base = d[b].data_ptr<float>();
    std::vector<int> rows;
    for (int cy = 0; cy < gh; ++cy)
      for (int cx = 0; cx < gw; ++cx) {
        const cv::Point2d xy((8 * cx + 4) * sx - 0.5, (8 * cy + 4) * sy - 0.5);
        const int u = static_cast<int>(std::floor(xy.x + 0.5)),
                  v = static_cast<int>(std::floor(xy.y + 0.5));
        if (u < 0 || v < 0 || u >= w || v >= h || !support[b].at<uchar>(v, u)) continue;
        s.xy.push_back(xy);
        rows.push_back(cy * gw + cx);
      }
    s.descriptors.create(static_cast<int>(rows.size()), dim, CV_32F);
    for (size_t i = 0; i < rows.size(); ++i)
      std::copy(base + rows[i] * dim, base + (rows[i] + 1) * dim,
                s.descriptors.ptr<float>(static_cast<int>(i)));
    return s;
  };
  const DescriptorSet ref_cells = cells(0);
  const uint64_t seed = DeriveSeed(options_.seed, pair.pair_id);
  Candidate best;
  bool have = false;
  for (size_t b = 1; b < images.size(); ++b) {
    const int k = turn_of[b];
    const DescriptorSet q_cells = cells(static_cast<int>(b));
    const std::vector<CyclicalMatch> m =
        CyclicalDistanceMatches(ref_cells, q_cells, options_.top_k);
    Candidate c;
    c.turn = k;
    c.matches = static_cast<int>(m.size());
    std::vector<Vec3> src, dst;
    for (const CyclicalMatch& cm : m) {
      Vec3 a, q;
      if (!LiftPixel(ref.depth, ref.K_crop, ref_cells.xy[cm.ref], &a)) continue;
      if (!LiftPixel(qry.depth, qry.K_crop, QuarterUnturn(q_cells.xy[cm.query], k, w, h), &q))
        continue;
      src.push_back(a);
      dst.push_back(q);
    }
    c.lifted = static_cast<int>(src.size());
    // One stream per turn, the same for every thread count.
    c.fit = RigidRansac(src, dst, options_.ransac, DeriveSeed(seed, std::to_string(k)));
    if (!have || Better(c, best)) best = std::move(c), have = true;
  }
  std::ostringstream msg;
  msg << ref_cells.xy.size() << " reference cells, " << best.matches << " cyclical matches, "
      << best.lifted << " lifted, " << best.fit.inliers << " rigid inliers (query turn "
      << 90 * best.turn << " deg)";
  if (!best.fit.ok) {
    p.message = "too few correspondences: " +
                (best.fit.reason.empty() ? std::string("no fit") : best.fit.reason) + "; " +
                msg.str() + "; identity";
    return p;
  }
  p.status = Status::kOk;
  p.R = best.fit.R;
  p.score = best.fit.inliers;
  p.message = msg.str();
  return p;
}

ZspOptions ZspOptionsFrom(const Options& o) {
  ZspOptions z;
  z.xfeat_weights = o.String("xfeat_weights");
  z.upscale = o.Double("upscale");
  z.top_k = static_cast<int>(o.Int("top_k"));
  z.turns = static_cast<int>(o.Int("turns"));
  z.use_masks = o.Bool("use_masks");
  z.threads = static_cast<int>(o.Int("threads"));
  z.seed = static_cast<uint64_t>(o.Int("seed"));
  z.ransac.iterations = static_cast<int>(o.Int("ransac_iterations"));
  z.ransac.inlier_threshold = o.Double("inlier_threshold");
  z.ransac.min_inliers = static_cast<int>(o.Int("min_inliers"));
  z.ransac.refinements = static_cast<int>(o.Int("refinements"));
  z.Check();
  return z;
}

std::unique_ptr<Method> CreateZspMethod(const Options& options) {
  return std::make_unique<ZspMethod>(ZspOptionsFrom(options));
}

MethodInfo ZspMethodInfo() {
  const ZspOptions d;
  MethodInfo info;
  info.name = "zsp";
  info.description =
      "ZSP (Goodwin et al., ECCV 2022), zero-shot, needs depth: cyclical-distance matches of "
      "dense descriptors (XFeat's, pretrained, in place of DINO ViT-S/8's), lifted to 3D with "
      "depth, rigid RANSAC (Umeyama); docs/depth.md";
  info.options = {
      OptionSpec::String("xfeat_weights", "",
                         "XFeat ONNX file (empty: the shipped nets/weights/xfeat.onnx)"),
      OptionSpec::Double("upscale", d.upscale,
                         "crop resize before XFeat (one descriptor cell = 8 / upscale pixels)",
                         0.25, 4),
      OptionSpec::Int("top_k", d.top_k,
                      "correspondences kept by cyclical distance (ZSP's K is 50 of 784 DINO "
                      "patches; these are 4,096 cells)",
                      3, 100000),
      OptionSpec::Int("turns", d.turns,
                      "query quarter turns tried (1, 2 or 4), the one with most inliers kept", 1,
                      4),
      OptionSpec::Bool("use_masks", d.use_masks,
                       "match inside the views' masks where the list has them (else inside the "
                       "non-zero depth)"),
      OptionSpec::Int("ransac_iterations", d.ransac.iterations, "three-point rigid hypotheses", 1,
                      1000000),
      OptionSpec::Double("inlier_threshold", d.ransac.inlier_threshold,
                         "3D residual of an inlier, times the reference points' RMS radius", 1e-6,
                         10),
      OptionSpec::Int("min_inliers", d.ransac.min_inliers,
                      "fewer rigid inliers: the identity, status fallback", 3, 100000),
      OptionSpec::Int("refinements", d.ransac.refinements, "least-squares refits on the inliers", 0,
                      100),
      OptionSpec::Int("seed", 0, "RANSAC seed (with the pair id)", 0, 9007199254740992.0),
      OptionSpec::Int("threads", d.threads, "LibTorch threads per instance (0: every core)", 0,
                      256),
      OptionSpec::Int("crop_size", 256, "crop side, pixels", 64, 2048),
  };
  for (auto& s : info.options)
    if (s.name == "threads") s.affects_results = false;
  info.crop_size_option = "crop_size";
  info.wants_depth = true;
  info.wants_masks = true;
  info.input_files = [](const Options& o) {
    const std::string x = o.String("xfeat_weights");
    return std::vector<std::pair<std::string, std::string>>{
        {"xfeat", x.empty() ? nets::XFeatDefaultPath() : x}};
  };
  return info;
}

}  // namespace grop::baselines
