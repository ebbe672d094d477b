#include "grop/learn/data.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <thread>

#include "grop/crop.h"
#include "grop/error.h"
#include "grop/learn/tensor.h"
#include "grop/random.h"
#include "grop/view_loader.h"
#include "grop/virtual_camera.h"

namespace grop::learn {

namespace fs = std::filesystem;

namespace {

struct RawView {
  cv::Mat rgb;    // CV_8UC3
  cv::Mat alpha;  // CV_32F in [0, 1], or empty
  cv::Mat mask;   // CV_8U, or empty
};

RawView LoadRaw(const fs::path& root, const PairView& v) {
  const fs::path file = fs::path(v.image).is_absolute() ? fs::path(v.image) : root / v.image;
  cv::Mat raw = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw IoError(file.string() + ": missing or not a readable image");
  if (raw.depth() == CV_16U) raw.convertTo(raw, CV_8U, 1.0 / 257.0);
  RawView out;
  if (raw.channels() == 4) {
    cv::cvtColor(raw, out.rgb, cv::COLOR_BGRA2RGB);
    cv::extractChannel(raw, out.alpha, 3);
    out.mask = out.alpha > 0;
    out.alpha.convertTo(out.alpha, CV_32F, 1.0 / 255.0);
  } else if (raw.channels() == 3) {
    cv::cvtColor(raw, out.rgb, cv::COLOR_BGR2RGB);
  } else {
    cv::cvtColor(raw, out.rgb, cv::COLOR_GRAY2RGB);
  }
  if (v.extra.contains("mask")) {
    const fs::path m = root / v.extra["mask"].get<std::string>();
    out.mask = cv::imread(m.string(), cv::IMREAD_GRAYSCALE);
    if (out.mask.empty()) throw IoError(m.string() + ": missing or unreadable mask");
  }
  return out;
}

cv::Mat Composite(const cv::Mat& fg, const cv::Mat& alpha, const cv::Mat& bg) {
  cv::Mat a, a3, f, b, out;
  cv::GaussianBlur(alpha, a, cv::Size(3, 3), 0);
  cv::merge(std::vector<cv::Mat>{a, a, a}, a3);
  fg.convertTo(f, CV_32F);
  bg.convertTo(b, CV_32F);
  cv::Mat mix = f.mul(a3) + b.mul(cv::Scalar::all(1.0) - a3);
  mix.convertTo(out, CV_8U);
  return out;
}

cv::Mat NoiseBackground(cv::Size size, Rng& rng) {
  // Smooth colour noise: a coarse random grid upsampled, plus a random base colour.
  const int cells = 4 + static_cast<int>(rng.Below(12));
  cv::Mat small(cells, cells, CV_8UC3);
  for (int y = 0; y < cells; ++y)
    for (int x = 0; x < cells; ++x) {
      // Last channel first (random.h, "Order of draws").
      const auto c2 = rng.Below(256), c1 = rng.Below(256), c0 = rng.Below(256);
      small.at<cv::Vec3b>(y, x) = cv::Vec3b(c0, c1, c2);
    }
  cv::Mat out;
  cv::resize(small, out, size, 0, 0, cv::INTER_CUBIC);
  return out;
}

// A background image as PairData keeps it: RGB, shrunk (INTER_AREA) so that its shorter side is
// at most kBackgroundSide px. Photos of several megapixels would otherwise be decoded for every
// training view; a window of the shrunk one is still sharper than the 256 px views it goes behind.
constexpr int kBackgroundSide = 384;

cv::Mat LoadBackground(const std::string& file) {
  cv::Mat img = cv::imread(file, cv::IMREAD_COLOR);
  if (img.empty()) throw IoError(file + ": cannot read background image");
  cv::cvtColor(img, img, cv::COLOR_BGR2RGB);
  const int side = std::min(img.cols, img.rows);
  if (side > kBackgroundSide) {
    const double f = static_cast<double>(kBackgroundSide) / side;
    cv::Mat small;
    cv::resize(img, small,
               cv::Size(std::max(1, static_cast<int>(std::lround(img.cols * f))),
                        std::max(1, static_cast<int>(std::lround(img.rows * f)))),
               0, 0, cv::INTER_AREA);
    img = small;
  }
  return img;
}

// A random window of `img` with the aspect ratio of `size`, its side U(0.25, 1) of the largest
// such window, placed uniformly, flipped left-right with probability 0.5, resized to `size`: a few
// dozen photos then give backgrounds at many scales and places, as COCO's 118k images do for the
// paper (PROTOCOL.md, "Objaverse pairs").
cv::Mat ImageBackground(const cv::Mat& img, cv::Size size, Rng& rng) {
  const double aspect = static_cast<double>(size.width) / size.height;
  const double full_w = std::min<double>(img.cols, img.rows * aspect);
  const double f = rng.Uniform(0.25, 1.0);
  const int w = std::clamp(static_cast<int>(std::lround(full_w * f)), 1, img.cols);
  const int h = std::clamp(static_cast<int>(std::lround(full_w * f / aspect)), 1, img.rows);
  const int x = static_cast<int>(rng.Below(static_cast<uint64_t>(img.cols - w) + 1));
  const int y = static_cast<int>(rng.Below(static_cast<uint64_t>(img.rows - h) + 1));
  const bool flip = rng.Uniform() < 0.5;
  cv::Mat out;
  cv::resize(img(cv::Rect(x, y, w, h)), out, size, 0, 0, cv::INTER_AREA);
  if (flip) cv::flip(out, out, 1);
  return out;
}

// Photometric augmentation (DataOptions::photometric_prob), in place on an 8-bit RGB image, every
// draw from `rng`: brightness x U(0.6, 1.4), contrast about the image's mean x U(0.7, 1.3),
// saturation (blend with the grey image) x U(0.6, 1.4), each channel x U(0.9, 1.1); then, with
// probability 0.5, a Gaussian blur of sigma U(0.3, 1.5) px; then, with probability 0.5, Gaussian
// pixel noise of sigma U(1, 8) grey levels from cv::RNG seeded by `rng` (its own generator, so the
// draws do not depend on the thread).
void Photometric(cv::Mat& img, Rng& rng) {
  const double brightness = rng.Uniform(0.6, 1.4), contrast = rng.Uniform(0.7, 1.3);
  const double saturation = rng.Uniform(0.6, 1.4);
  double gain[3];
  for (double& g : gain) g = rng.Uniform(0.9, 1.1);
  const bool blur = rng.Uniform() < 0.5;
  const double blur_sigma = rng.Uniform(0.3, 1.5);
  const bool noise = rng.Uniform() < 0.5;
  const double noise_sigma = rng.Uniform(1.0, 8.0);
  const uint64_t noise_seed = rng.NextU64();
  cv::Mat f, grey, grey3;
  img.convertTo(f, CV_32F);
  cv::cvtColor(f, grey, cv::COLOR_RGB2GRAY);
  cv::merge(std::vector<cv::Mat>{grey, grey, grey}, grey3);
  f = grey3 + saturation * (f - grey3);
  // (A plain double added to a 3-channel Mat would reach the first channel only: Scalar::all.)
  const cv::Scalar mean = cv::Scalar::all(cv::mean(grey)[0]);
  f = (f - mean) * contrast + mean;
  cv::multiply(f, cv::Scalar(gain[0] * brightness, gain[1] * brightness, gain[2] * brightness), f);
  if (blur) cv::GaussianBlur(f, f, cv::Size(0, 0), blur_sigma);
  if (noise) {
    cv::Mat n(f.size(), f.type());
    cv::RNG(noise_seed).fill(n, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(noise_sigma));
    f += n;
  }
  f.convertTo(img, CV_8U);  // saturates to [0, 255]
}

// The box of a view turned by theta about the principal point: the bounding box of the turned
// corners (an over-approximation used when there is no mask).
Box RotatedBox(const Box& b, const Mat3& K, double theta_deg) {
  const Mat3 rz = RotZ(RadFromDeg(theta_deg));
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (double u : {b.x, b.x + b.w})
    for (double v : {b.y, b.y + b.h}) {
      const double du = u - 0.5 - K(0, 2), dv = v - 0.5 - K(1, 2);
      const double ru = rz(0, 0) * du + rz(0, 1) * dv + K(0, 2) + 0.5;
      const double rv = rz(1, 0) * du + rz(1, 1) * dv + K(1, 2) + 0.5;
      x0 = std::min(x0, ru), x1 = std::max(x1, ru), y0 = std::min(y0, rv), y1 = std::max(y1, rv);
    }
  return {x0, y0, x1 - x0, y1 - y0};
}

// Whether turning a view by theta about its principal point keeps at least half of the object's
// box inside the image. A real object near the image's edge (LM-O's 640x480 frames) can be turned
// out of the frame, which leaves no crop; GROP-Synth's and Objaverse's objects are centred on the
// principal point and always stay.
bool TurnKeepsTheObject(const Box& b, const Mat3& K, double theta_deg, int cols, int rows) {
  const Box r = RotatedBox(b, K, theta_deg);
  const double w = std::min<double>(cols, r.x + r.w) - std::max(0.0, r.x);
  const double h = std::min<double>(rows, r.y + r.h) - std::max(0.0, r.y);
  return w > 0 && h > 0 && w * h >= 0.5 * r.w * r.h;
}

// Pastes `occluder`'s object (its RGB where its alpha is, cut to the alpha's box) over `img` with
// its longer side `side` px and its centre at (cx, cy), clipped to the image; edges blended by the
// alpha blurred as Composite blurs it.
void PasteOccluder(cv::Mat& img, const RawView& occluder, double side, double cx, double cy) {
  const std::optional<Box> ob = MaskBoundingBox(occluder.alpha > 0);
  if (!ob || side < 2) return;
  const cv::Rect src(static_cast<int>(ob->x), static_cast<int>(ob->y),
                     std::max(1, static_cast<int>(ob->w)), std::max(1, static_cast<int>(ob->h)));
  const cv::Rect in_src = src & cv::Rect(0, 0, occluder.rgb.cols, occluder.rgb.rows);
  if (in_src.empty()) return;
  const double scale = side / std::max(in_src.width, in_src.height);
  const cv::Size size(std::max(1, static_cast<int>(std::lround(in_src.width * scale))),
                      std::max(1, static_cast<int>(std::lround(in_src.height * scale))));
  cv::Mat rgb, alpha;
  cv::resize(occluder.rgb(in_src), rgb, size, 0, 0, cv::INTER_AREA);
  cv::resize(occluder.alpha(in_src), alpha, size, 0, 0, cv::INTER_AREA);
  const cv::Rect dst(static_cast<int>(std::lround(cx - 0.5 * size.width)),
                     static_cast<int>(std::lround(cy - 0.5 * size.height)), size.width,
                     size.height);
  const cv::Rect in_img = dst & cv::Rect(0, 0, img.cols, img.rows);
  if (in_img.empty()) return;
  const cv::Rect part(in_img.x - dst.x, in_img.y - dst.y, in_img.width, in_img.height);
  cv::Mat region = img(in_img);
  Composite(rgb(part), alpha(part), region).copyTo(region);
}

}  // namespace

PairData::PairData(const PairList& list, DataOptions options)
    : list_(list), o_(std::move(options)), root_(DatasetRoot(list)) {
  // Only data that draws backgrounds decodes them (validation, augment false, never does).
  if (!o_.backgrounds.empty() && o_.augment && o_.background_prob > 0) {
    std::vector<std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(
             o_.backgrounds, fs::directory_options::follow_directory_symlink)) {
      const std::string ext = e.path().extension().string();
      if (ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".JPG")
        files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) throw UsageError("no images in backgrounds folder " + o_.backgrounds);
    // Decoded once, here, and kept (shrunk: LoadBackground) for every draw of every epoch.
    backgrounds_.resize(files.size());
    std::vector<std::exception_ptr> errors(files.size());
    const size_t threads = std::clamp<size_t>(std::thread::hardware_concurrency(), 1, 8);
    std::vector<std::thread> pool;
    for (size_t t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (size_t i = t; i < files.size(); i += threads) {
          try {
            backgrounds_[i] = LoadBackground(files[i]);
          } catch (...) {
            errors[i] = std::current_exception();
          }
        }
      });
    for (auto& t : pool) t.join();
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
  }
}

std::vector<size_t> PairData::Order(int epoch) const {
  std::vector<size_t> idx(list_.pairs.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  if (!o_.augment) return idx;
  Rng rng(o_.seed, "order/" + std::to_string(epoch));
  for (size_t i = idx.size(); i > 1; --i) std::swap(idx[i - 1], idx[rng.Below(i)]);
  return idx;
}

void PairData::MakeOne(size_t index, int epoch, torch::Tensor& ref, torch::Tensor& qry,
                       torch::Tensor& rgt) const {
  const Pair& p = list_.pairs[index];
  Rng rng(o_.seed, "aug/" + std::to_string(epoch) + "/" + p.id);
  Mat3 gt = p.R_gt;
  // A shared turn of both views (shared_turn_prob; its own stream, so that the other draws stay
  // as they were): both cameras rolled by phi, R_gt conjugated.
  double phi = 0;
  if (o_.augment && o_.shared_turn_prob > 0) {
    Rng srng(o_.seed, "aug-shared/" + std::to_string(epoch) + "/" + p.id);
    if (srng.Uniform() < o_.shared_turn_prob) phi = srng.Uniform(-180.0, 180.0);
  }
  if (phi != 0) gt = RotZ(RadFromDeg(phi)) * gt * RotZ(RadFromDeg(-phi));
  Mat3 virtual_camera[2];  // each crop's (grop/virtual_camera.h), for DataOptions::virtual_camera
  for (int role = 0; role < 2; ++role) {
    const PairView& v = role == 0 ? p.reference : p.query;
    RawView raw = LoadRaw(root_, v);
    cv::Mat img = raw.rgb;
    Box box = v.bbox;
    const bool bg = o_.augment && !raw.alpha.empty() && rng.Uniform() < o_.background_prob;
    if (!raw.alpha.empty()) {
      cv::Mat back = cv::Mat(img.size(), CV_8UC3, cv::Scalar::all(0));
      if (bg) {
        if (backgrounds_.empty()) {
          back = NoiseBackground(img.size(), rng);
        } else {
          const cv::Mat& photo = backgrounds_[rng.Below(backgrounds_.size())];
          // The window's draws from their own stream, so that the draws after them stay.
          Rng wrng(o_.seed, "aug-background/" + std::to_string(epoch) + "/" + p.id + "/" +
                                std::to_string(role));
          back = ImageBackground(photo, img.size(), wrng);
        }
      }
      img = Composite(raw.rgb, raw.alpha, back);
    }
    if (v.inplane_deg != 0) {  // the list's own in-plane rotation (test-style lists)
      img = RotateInplane(img, v.K, v.inplane_deg, cv::INTER_LINEAR);
    }
    if (phi != 0) {
      img = RotateInplane(img, v.K, phi, cv::INTER_LINEAR);
      std::optional<Box> mb;
      if (!raw.mask.empty()) {
        cv::Mat m = raw.mask;
        if (v.inplane_deg != 0) m = RotateInplane(m, v.K, v.inplane_deg, cv::INTER_NEAREST);
        mb = MaskBoundingBox(RotateInplane(m, v.K, phi, cv::INTER_NEAREST));
      }
      box = SquareBox(mb ? *mb : RotatedBox(box, v.K, phi), img.cols, img.rows);
    }
    // (The draw for the reference is skipped: training draws stay as they always were.)
    const bool turn = role == 1 && (o_.augment ? rng.Uniform() < o_.inplane_prob : o_.inplane_all);
    if (turn) {
      // Validation (inplane_all) turns as the test lists do; training up to inplane_max_deg.
      const double max_deg = o_.augment ? o_.inplane_max_deg : 180.0;
      const double theta = rng.Uniform(-max_deg, max_deg);
      // A turn that would take the object out of the frame is not made: the query stays as it is.
      if (TurnKeepsTheObject(box, v.K, theta, img.cols, img.rows)) {
        img = RotateInplane(img, v.K, theta, cv::INTER_LINEAR);
        std::optional<Box> mb;
        if (!raw.mask.empty()) {
          cv::Mat m = raw.mask;
          if (v.inplane_deg != 0) m = RotateInplane(m, v.K, v.inplane_deg, cv::INTER_NEAREST);
          if (phi != 0) m = RotateInplane(m, v.K, phi, cv::INTER_NEAREST);
          mb = MaskBoundingBox(RotateInplane(m, v.K, theta, cv::INTER_NEAREST));
        }
        const Box object = mb ? *mb : RotatedBox(box, v.K, theta);
        box = SquareBox(object, img.cols, img.rows);
        gt = RotZ(RadFromDeg(theta)) * gt;
      }
    }
    if (o_.augment && o_.occlude_prob > 0) {
      // Its own stream, so that the other draws stay as they were.
      Rng orng(o_.seed,
               "aug-occlude/" + std::to_string(epoch) + "/" + p.id + "/" + std::to_string(role));
      if (orng.Uniform() < o_.occlude_prob) {
        const Pair& other = list_.pairs[orng.Below(list_.pairs.size())];
        const RawView occ = LoadRaw(root_, orng.Uniform() < 0.5 ? other.reference : other.query);
        const double side = orng.Uniform(0.3, 0.7) * std::max(box.w, box.h);
        const double cx = box.x + orng.Uniform() * box.w, cy = box.y + orng.Uniform() * box.h;
        if (!occ.alpha.empty()) PasteOccluder(img, occ, side, cx, cy);
      }
    }
    if (o_.augment && o_.photometric_prob > 0) {
      Rng prng(o_.seed, "aug-photometric/" + std::to_string(epoch) + "/" + p.id + "/" +
                            std::to_string(role));
      if (prng.Uniform() < o_.photometric_prob) Photometric(img, prng);
    }
    const CropTransform transform = CropTransform::FromBox(box, o_.crop_size);
    (role == 0 ? ref : qry) = CropToTensor(CropImage(img, transform), o_.input_size);
    // Turns are about the principal point, so the view's K is the turned image's too.
    if (o_.virtual_camera)
      virtual_camera[role] = CropCentreRotation(transform.CropK(v.K), o_.crop_size, o_.crop_size);
  }
  if (o_.virtual_camera) gt = ApparentFromCamera(gt, virtual_camera[0], virtual_camera[1]);
  rgt = RotationsToTensor({gt})[0];
}

Batch PairData::Make(const std::vector<size_t>& indices, int epoch) const {
  const size_t n = indices.size();
  std::vector<torch::Tensor> refs(n), qrys(n), gts(n);
  std::vector<std::exception_ptr> errors(n);
  auto work = [&](size_t begin, size_t step) {
    for (size_t i = begin; i < n; i += step) {
      try {
        MakeOne(indices[i], epoch, refs[i], qrys[i], gts[i]);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const size_t threads = std::max<size_t>(1, std::min<size_t>(o_.threads, n));
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work, t, threads);
  work(0, threads);
  for (auto& t : pool) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
  Batch b;
  b.ref = torch::stack(refs);
  b.qry = torch::stack(qrys);
  b.R_gt = torch::stack(gts);
  for (size_t i : indices) b.pair_ids.push_back(list_.pairs[i].id);
  return b;
}

std::pair<PairList, PairList> SplitByObject(const PairList& list, int val_objects) {
  const auto objects = list.Objects();
  if (val_objects < 0 || static_cast<size_t>(val_objects) >= objects.size())
    throw UsageError("cannot hold out " + std::to_string(val_objects) + " of the " +
                     std::to_string(objects.size()) + " objects of list \"" + list.name +
                     "\" for validation");
  const std::set<std::string> val(objects.end() - val_objects, objects.end());
  PairList train = list, held = list;
  train.pairs.clear();
  held.pairs.clear();
  for (const auto& p : list.pairs) (val.count(p.object) ? held : train).pairs.push_back(p);
  train.name += "-train";
  held.name += "-val";
  train.Reindex();
  held.Reindex();
  return {train, held};
}

}  // namespace grop::learn
