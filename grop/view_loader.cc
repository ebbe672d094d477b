#include "grop/view_loader.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "grop/error.h"
#include "grop/files.h"

namespace grop {

namespace {

std::filesystem::path Resolve(const std::filesystem::path& root, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() ? path : root / path;
}

cv::Mat Background(const std::filesystem::path& root, const PairView& view, cv::Size size) {
  auto it = view.extra.find("background");
  if (it == view.extra.end() || it->is_null()) return cv::Mat(size, CV_8UC3, cv::Scalar::all(0));
  const Json& bg = *it;
  if (bg.contains("color")) {
    const auto& c = bg["color"];
    return cv::Mat(size, CV_8UC3,
                   cv::Scalar(c.at(0).get<double>(), c.at(1).get<double>(), c.at(2).get<double>()));
  }
  const auto file = Resolve(root, bg.at("image").get<std::string>());
  cv::Mat img = cv::imread(file.string(), cv::IMREAD_COLOR);
  if (img.empty()) throw IoError(file.string() + ": cannot read background image");
  cv::cvtColor(img, img, cv::COLOR_BGR2RGB);
  // Resize to cover, then centre-crop.
  const double s = std::max(double(size.width) / img.cols, double(size.height) / img.rows);
  cv::Mat scaled;
  cv::resize(img, scaled, cv::Size(), s, s, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  const int x = (scaled.cols - size.width) / 2, y = (scaled.rows - size.height) / 2;
  return scaled(cv::Rect(std::max(x, 0), std::max(y, 0), size.width, size.height)).clone();
}

}  // namespace

std::filesystem::path DatasetRoot(const PairList& list) {
  const std::filesystem::path root(list.dataset.value("root", std::string(".")));
  if (root.is_absolute() || list.source.empty()) return root;
  return list.source.parent_path() / root;
}

cv::Mat LoadViewImage(const std::filesystem::path& root, const PairView& view) {
  const auto file = Resolve(root, view.image);
  cv::Mat raw = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw IoError(file.string() + ": missing or not a readable image");
  if (raw.depth() == CV_16U) raw.convertTo(raw, CV_8U, 1.0 / 257.0);
  if (raw.depth() != CV_8U) throw IoError(file.string() + ": unsupported pixel type");
  cv::Mat rgb;
  if (raw.channels() == 1) {
    cv::cvtColor(raw, rgb, cv::COLOR_GRAY2RGB);
  } else if (raw.channels() == 3) {
    cv::cvtColor(raw, rgb, cv::COLOR_BGR2RGB);
  } else if (raw.channels() == 4) {
    cv::Mat fg, alpha, a3;
    cv::cvtColor(raw, fg, cv::COLOR_BGRA2RGB);
    cv::extractChannel(raw, alpha, 3);
    cv::GaussianBlur(alpha, alpha, cv::Size(3, 3), 0);  // PROTOCOL.md: 3x3 Gaussian on alpha
    cv::merge(std::vector<cv::Mat>{alpha, alpha, alpha}, a3);
    const auto bg_it = view.extra.find("background");
    if (bg_it == view.extra.end() || bg_it->is_null()) {
      // Black background: fg * alpha in 8-bit arithmetic (the hot path of GROP-Synth lists).
      cv::multiply(fg, a3, rgb, 1.0 / 255.0);
    } else {
      const cv::Mat bg = Background(root, view, fg.size());
      cv::Mat af, fgf, bgf;
      a3.convertTo(af, CV_32F, 1.0 / 255.0);
      fg.convertTo(fgf, CV_32F);
      bg.convertTo(bgf, CV_32F);
      cv::Mat out = fgf.mul(af) + bgf.mul(cv::Scalar::all(1.0) - af);
      out.convertTo(rgb, CV_8U);
    }
  } else {
    throw IoError(file.string() + ": unsupported channel count " + std::to_string(raw.channels()));
  }
  if (view.inplane_deg != 0) rgb = RotateInplane(rgb, view.K, view.inplane_deg, cv::INTER_LINEAR);
  return rgb;
}

cv::Mat RotateInplane(const cv::Mat& image, const Mat3& K, double deg, int interpolation) {
  // RotZ(theta) moves (du, dv) = (u - cx, v - cy) to (c du - s dv, s du + c dv) when fx = fy.
  // Built in double rather than with cv::getRotationMatrix2D, whose centre is a float.
  const double th = RadFromDeg(deg), c = std::cos(th), s = std::sin(th);
  const double cx = K(0, 2), cy = K(1, 2);
  const cv::Mat m = (cv::Mat_<double>(2, 3) << c, -s, cx - c * cx + s * cy,  //
                     s, c, cy - s * cx - c * cy);
  cv::Mat out;
  cv::warpAffine(image, out, m, image.size(), interpolation, cv::BORDER_CONSTANT,
                 cv::Scalar::all(0));
  return out;
}

cv::Mat DecodeDepthPng(const std::string& bytes, double depth_scale_mm, cv::Size expected,
                       const std::string& file) {
  if (!(depth_scale_mm >= kMinDepthScaleMm && depth_scale_mm <= kMaxDepthScaleMm))
    throw FormatError(file, "",
                      "depth_scale " + std::to_string(depth_scale_mm) +
                          " is outside [1e-06, 1000] millimetres per PNG step");
  cv::Mat raw;
  if (!bytes.empty()) {
    try {
      const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
      raw = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      raw.release();
    }
  }
  if (raw.empty()) throw FormatError(file, "", "not a readable depth image");
  if (raw.type() != CV_16UC1)
    throw FormatError(file, "",
                      "a depth image must be 16-bit single-channel (BOP's convention), got " +
                          std::to_string(8 << (raw.depth() / 2)) + "-bit with " +
                          std::to_string(raw.channels()) + " channel(s)");
  if (expected.area() > 0 && raw.size() != expected)
    throw FormatError(file, "",
                      "depth image is " + std::to_string(raw.cols) + "x" +
                          std::to_string(raw.rows) + ", its RGB image " +
                          std::to_string(expected.width) + "x" + std::to_string(expected.height));
  cv::Mat metres;
  raw.convertTo(metres, CV_32F, depth_scale_mm / 1000.0);
  return metres;
}

cv::Mat LoadViewDepth(const std::filesystem::path& root, const PairView& view,
                      cv::Size image_size) {
  if (view.depth.empty()) return {};
  const auto file = Resolve(root, view.depth);
  std::string bytes;
  try {
    bytes = ReadFile(file);
  } catch (const std::exception&) {
    throw IoError(file.string() + ": depth image missing or unreadable");
  }
  cv::Mat depth = DecodeDepthPng(bytes, view.depth_scale, image_size, file.string());
  if (view.inplane_deg != 0)
    depth = RotateInplane(depth, view.K, view.inplane_deg, cv::INTER_NEAREST);
  return depth;
}

cv::Mat LoadViewMask(const std::filesystem::path& root, const PairView& view, cv::Size image_size) {
  const auto it = view.extra.find("mask");
  if (it == view.extra.end() || !it->is_string() || it->get<std::string>().empty()) return {};
  const auto file = Resolve(root, it->get<std::string>());
  cv::Mat m = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw IoError(file.string() + ": mask missing or unreadable");
  if (m.size() != image_size)
    throw FormatError(file.string(), "",
                      "mask is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                          ", its RGB image " + std::to_string(image_size.width) + "x" +
                          std::to_string(image_size.height));
  cv::threshold(m, m, 0, 255, cv::THRESH_BINARY);
  if (view.inplane_deg != 0) m = RotateInplane(m, view.K, view.inplane_deg, cv::INTER_NEAREST);
  return m;
}

ViewInput MakeViewInput(const std::filesystem::path& root, const PairView& view, int crop_size,
                        bool with_full_image) {
  ViewInputOptions o;
  o.crop_size = crop_size;
  o.full_image = with_full_image;
  return MakeViewInput(root, view, o);
}

ViewInput MakeViewInput(const std::filesystem::path& root, const PairView& view,
                        const ViewInputOptions& options) {
  const int crop_size = options.crop_size;
  const bool with_full_image = options.full_image;
  ViewInput in;
  cv::Mat image = LoadViewImage(root, view);
  const CropTransform t = CropTransform::FromBox(view.bbox, crop_size);
  in.crop = CropImage(image, t);
  in.K_crop = t.CropK(view.K);
  if (options.depth && !view.depth.empty())
    in.depth = CropImageNearest(LoadViewDepth(root, view, image.size()), t);
  if (options.mask) {
    const cv::Mat mask = LoadViewMask(root, view, image.size());
    if (!mask.empty()) in.mask = CropImageNearest(mask, t);
  }
  if (with_full_image) {
    in.image = image;
    in.bbox = view.bbox;
    in.K = view.K;
  }
  return in;
}

}  // namespace grop
