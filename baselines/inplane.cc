#include "baselines/inplane.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "baselines/image_mask.h"
#include "grop/error.h"
#include "grop/virtual_camera.h"

namespace grop::baselines {

namespace {

const std::vector<std::string> kPivots = {"centroid", "principal"};
const std::vector<std::string> kScales = {"area", "focal", "none"};

// The angle in (-180, 180] degrees.
double Wrap(double deg) {
  double w = std::fmod(deg, 360.0);
  if (w <= -180.0) w += 360.0;
  if (w > 180.0) w -= 360.0;
  return w;
}

// Normalised correlation from sums; 0 when either side has no variance.
double Correlation(double sab, double saa, double sbb) {
  const double d = saa * sbb;
  return d > 1e-18 ? sab / std::sqrt(d) : 0.0;
}

}  // namespace

void InplaneOptions::Check() const {
  auto bad = [](const std::string& m) { throw UsageError("inplane: " + m); };
  if (!(step_deg > 0 && step_deg <= 90)) bad("step_deg must be in (0, 90]");
  if (!(refine_deg > 0 && refine_deg <= step_deg)) bad("refine_deg must be in (0, step_deg]");
  if (refine_top < 0) bad("refine_top must be >= 0");
  if (size < 16 || size > 1024) bad("size must be in [16, 1024]");
  if (!(w_grey >= 0 && w_grad >= 0 && w_iou >= 0)) bad("weights must be >= 0");
  if (!(w_grey + w_grad + w_iou > 0)) bad("at least one of w_grey, w_grad, w_iou must be > 0");
  if (std::find(kPivots.begin(), kPivots.end(), pivot) == kPivots.end())
    bad("pivot must be centroid or principal");
  if (std::find(kScales.begin(), kScales.end(), scale) == kScales.end())
    bad("scale must be area, focal or none");
  if (mask_margin < 0) bad("mask_margin must be >= 0");
}

InplaneSearch::InplaneSearch(const InplaneOptions& o) : options_(o) {
  options_.Check();
}

InplaneSearch::View InplaneSearch::Prepare(const cv::Mat& rgb, const Mat3& K_crop) const {
  View v;
  // One scale for both axes, so that a turn stays a turn at the working resolution.
  const double s = static_cast<double>(options_.size) / std::max(rgb.cols, rgb.rows);
  const cv::Size work(std::max(1, static_cast<int>(std::lround(rgb.cols * s))),
                      std::max(1, static_cast<int>(std::lround(rgb.rows * s))));
  cv::Mat grey, mask;
  GreyFromRgb(rgb).convertTo(grey, CV_32F, 1.0 / 255.0);
  ContentMask(rgb, options_.mask_margin).convertTo(mask, CV_32F, 1.0 / 255.0);
  cv::resize(grey, grey, work, 0, 0, cv::INTER_AREA);
  cv::resize(mask, mask, work, 0, 0, cv::INTER_AREA);
  cv::Mat gx, gy;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  cv::merge(std::vector<cv::Mat>{grey, gx, gy, mask}, v.planes);
  const cv::Moments m = cv::moments(mask);
  v.area = m.m00;
  if (m.m00 > 0) v.centroid = {m.m10 / m.m00, m.m01 / m.m00};
  v.edges = cv::sum(gx.mul(gx))[0] + cv::sum(gy.mul(gy))[0];
  // Crop pixel centres u map to (u + 0.5) s - 0.5 at the working resolution.
  auto to_work = [s](double u) { return (u + 0.5) * s - 0.5; };
  v.principal = {to_work(K_crop(0, 2)), to_work(K_crop(1, 2))};
  const double f = K_crop(0, 0) * s;
  v.focal = std::isfinite(f) && f > 0 ? f : 0.0;
  return v;
}

double InplaneSearch::Similarity(const View& ref, const View& query, double deg) const {
  const InplaneOptions& o = options_;
  double k = 1.0;
  if (o.scale == "area" && ref.area > 0 && query.area > 0) k = std::sqrt(query.area / ref.area);
  if (o.scale == "focal" && ref.focal > 0 && query.focal > 0) k = query.focal / ref.focal;
  const bool centroid = o.pivot == "centroid";
  const cv::Point2d cr = centroid ? ref.centroid : ref.principal;
  const cv::Point2d cq = centroid ? query.centroid : query.principal;
  const double th = RadFromDeg(deg), c = std::cos(th), s = std::sin(th);
  // p_query = k R2 (p_ref - c_ref) + c_query, the forward map (as grop::RotateInplane's).
  const cv::Mat M = (cv::Mat_<double>(2, 3) << k * c, -k * s, cq.x - k * (c * cr.x - s * cr.y),
                     k * s, k * c, cq.y - k * (s * cr.x + c * cr.y));
  cv::Mat warped;
  cv::warpAffine(ref.planes, warped, M, query.planes.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::Scalar::all(0));
  // Weighted grey sums, gradient sums, mask sums.
  double sw = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  double gab = 0, gaa = 0, inter = 0, uni = 0;
  const float cf = static_cast<float>(c), sf = static_cast<float>(s);
  for (int y = 0; y < warped.rows; ++y) {
    const cv::Vec4f* a = warped.ptr<cv::Vec4f>(y);
    const cv::Vec4f* b = query.planes.ptr<cv::Vec4f>(y);
    for (int x = 0; x < warped.cols; ++x) {
      const float w = a[x][3] * b[x][3];
      sw += w;
      sa += w * a[x][0];
      sb += w * b[x][0];
      saa += w * a[x][0] * a[x][0];
      sbb += w * b[x][0] * b[x][0];
      sab += w * a[x][0] * b[x][0];
      // The reference's gradient vectors turn with the image.
      const float gx = cf * a[x][1] - sf * a[x][2], gy = sf * a[x][1] + cf * a[x][2];
      gab += gx * b[x][1] + gy * b[x][2];
      gaa += gx * gx + gy * gy;
      inter += std::min(a[x][3], b[x][3]);
      uni += std::max(a[x][3], b[x][3]);
    }
  }
  double grey = 0;
  if (sw > 1e-9) grey = Correlation(sab - sa * sb / sw, saa - sa * sa / sw, sbb - sb * sb / sw);
  const double grad = Correlation(gab, gaa, query.edges);
  const double iou = uni > 0 ? inter / uni : 0.0;
  return (o.w_grey * grey + o.w_grad * grad + o.w_iou * iou) / (o.w_grey + o.w_grad + o.w_iou);
}

std::string InplaneSearch::Unusable(const View& ref, const View& query) {
  for (const auto& [v, role] : {std::pair{&ref, "reference"}, std::pair{&query, "query"}}) {
    if (!(v->area >= 1.0)) return std::string("no content in the ") + role + " crop";
    if (!(v->edges > 1e-9)) return std::string("no edges in the ") + role + " crop (blank)";
  }
  return "";
}

InplaneSearch::Result InplaneSearch::Search(const View& ref, const View& query) const {
  const InplaneOptions& o = options_;
  Result r;
  // Similarities by angle in micro-degrees, so that no angle is evaluated twice.
  std::map<int64_t, double> seen;
  auto eval = [&](double deg) {
    deg = Wrap(deg);
    const int64_t key = std::llround(deg * 1e6);
    auto it = seen.find(key);
    if (it != seen.end()) return it->second;
    ++r.evaluations;
    return seen[key] = Similarity(ref, query, deg);
  };
  const int n = std::max(1, static_cast<int>(std::lround(360.0 / o.step_deg)));
  const double step = 360.0 / n;
  std::vector<double> coarse(n);
  for (int i = 0; i < n; ++i) coarse[i] = eval(i * step);
  // Local maxima of the circular grid, best first (ties: the lower index, for determinism).
  std::vector<int> peaks;
  for (int i = 0; i < n; ++i) {
    const double prev = coarse[(i + n - 1) % n], next = coarse[(i + 1) % n];
    if (n < 3 || (coarse[i] >= prev && coarse[i] >= next)) peaks.push_back(i);
  }
  std::stable_sort(peaks.begin(), peaks.end(), [&](int a, int b) { return coarse[a] > coarse[b]; });
  double best_deg = 0, best = -2.0;
  for (int i = 0; i < n; ++i)
    if (coarse[i] > best) best = coarse[i], best_deg = i * step;
  const int half = static_cast<int>(std::ceil(step / o.refine_deg - 1e-9)) - 1;
  for (size_t p = 0; p < peaks.size() && static_cast<int>(p) < o.refine_top; ++p) {
    const double centre = peaks[p] * step;
    for (int j = -half; j <= half; ++j) {
      const double deg = centre + j * o.refine_deg;
      const double v = eval(deg);
      if (v > best) best = v, best_deg = Wrap(deg);
    }
  }
  // Parabola through the best angle and its neighbours at +-refine_deg.
  r.deg = best_deg;
  r.score = best;
  if (o.refine_top > 0) {
    const double h = std::min(o.refine_deg, step);
    const double lo = eval(best_deg - h), hi = eval(best_deg + h);
    const double curv = lo - 2 * best + hi;
    if (curv < 0 && lo <= best && hi <= best)
      r.deg = Wrap(best_deg + std::clamp(0.5 * (lo - hi) / curv, -0.5, 0.5) * h);
  }
  return r;
}

InplaneOptions InplaneOptionsFrom(const Options& options) {
  InplaneOptions o;
  o.step_deg = options.Double("step_deg");
  o.refine_deg = options.Double("refine_deg");
  o.refine_top = static_cast<int>(options.Int("refine_top"));
  o.size = static_cast<int>(options.Int("size"));
  o.w_grey = options.Double("w_grey");
  o.w_grad = options.Double("w_grad");
  o.w_iou = options.Double("w_iou");
  o.pivot = options.String("pivot");
  o.scale = options.String("scale");
  o.mask_margin = static_cast<int>(options.Int("mask_margin"));
  o.Check();
  return o;
}

InplaneMethod::InplaneMethod(const Options& options)
    : search_(InplaneOptionsFrom(options)), virtual_camera_(options.Bool("virtual_camera")) {}

Prediction InplaneMethod::Predict(const PairInput& pair) {
  const InplaneSearch::View ref = search_.Prepare(pair.reference.crop, pair.reference.K_crop);
  const InplaneSearch::View query = search_.Prepare(pair.query.crop, pair.query.K_crop);
  Prediction p;
  if (const std::string why = InplaneSearch::Unusable(ref, query); !why.empty()) {
    p.score = 0;
    p.status = Status::kFallback;
    p.message = why + "; identity";
    return p;
  }
  const InplaneSearch::Result r = search_.Search(ref, query);
  p.R = RotZ(RadFromDeg(r.deg));
  if (virtual_camera_) p.R = CameraFromCrops(p.R, pair);
  p.score = r.score;
  return p;
}

MethodInfo InplaneMethodInfo() {
  const InplaneOptions d;
  MethodInfo info;
  info.name = "inplane";
  info.description =
      "2D in-plane rotation search: the reference crop turned over a grid of angles, refined, "
      "scored by grey and gradient correlation and content-mask IoU with the query; R = RotZ";
  info.options = {
      OptionSpec::Double("step_deg", d.step_deg, "coarse grid spacing, degrees", 0.1, 90),
      OptionSpec::Double("refine_deg", d.refine_deg,
                         "refinement spacing around the best coarse angles, degrees (at most "
                         "step_deg)",
                         0.01, 90),
      OptionSpec::Int("refine_top", d.refine_top, "coarse local maxima refined (0 = none)", 0, 72),
      OptionSpec::Int("size", d.size, "working resolution, pixels (crops resized to size x size)",
                      16, 1024),
      OptionSpec::Double("w_grey", d.w_grey, "weight of the grey-level correlation", 0, 100),
      OptionSpec::Double("w_grad", d.w_grad, "weight of the gradient-vector correlation", 0, 100),
      OptionSpec::Double("w_iou", d.w_iou, "weight of the content masks' IoU", 0, 100),
      OptionSpec::String("pivot", d.pivot,
                         "turn about each crop's content centroid or its principal point", kPivots),
      OptionSpec::String("scale", d.scale,
                         "reference-to-query scale: content area ratio, crop focal ratio, or 1",
                         kScales),
      OptionSpec::Int("mask_margin", d.mask_margin,
                      "content mask shrunk away from the zero padding, crop pixels", 0, 64),
      VirtualCameraOptionSpec(),
      OptionSpec::Int("crop_size", 256, "crop side, pixels", 64, 2048),
  };
  info.crop_size_option = "crop_size";
  return info;
}

}  // namespace grop::baselines
