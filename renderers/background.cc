#include "renderers/background.h"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/error.h"
#include "grop/random.h"

namespace grop::render {

namespace fs = std::filesystem;

BackgroundOptions BackgroundOptions::Parse(const std::string& spec) {
  BackgroundOptions o;
  if (spec.empty() || spec == "transparent") return o;
  if (spec == "noise") {
    o.kind = Kind::kNoise;
    return o;
  }
  if (spec.rfind("color:", 0) == 0) {
    int r, g, b;
    char extra;
    if (std::sscanf(spec.c_str() + 6, "%d,%d,%d%c", &r, &g, &b, &extra) != 3 || r < 0 || r > 255 ||
        g < 0 || g > 255 || b < 0 || b > 255)
      throw UsageError("background '" + spec + "': expected color:R,G,B with values 0..255");
    o.kind = Kind::kColor;
    o.color = cv::Vec3b(r, g, b);
    return o;
  }
  if (spec.rfind("images:", 0) == 0 && spec.size() > 7) {
    o.kind = Kind::kImages;
    o.folder = spec.substr(7);
    return o;
  }
  throw UsageError("background '" + spec +
                   "': expected transparent, color:R,G,B, noise or images:FOLDER");
}

OrderedJson BackgroundOptions::ToJson() const {
  switch (kind) {
    case Kind::kTransparent:
      return {{"kind", "transparent"}};
    case Kind::kColor:
      return {{"kind", "color"}, {"rgb", {color[0], color[1], color[2]}}};
    case Kind::kNoise:
      return {{"kind", "noise"}, {"blend", "alpha blurred 3x3 Gaussian"}};
    case Kind::kImages:
      return {
          {"kind", "images"}, {"folder", folder.string()}, {"blend", "alpha blurred 3x3 Gaussian"}};
  }
  return {};
}

std::vector<fs::path> ListBackgroundImages(const BackgroundOptions& o) {
  std::vector<fs::path> out;
  if (o.kind != BackgroundOptions::Kind::kImages) return out;
  std::error_code ec;
  if (!fs::is_directory(o.folder, ec))
    throw UsageError("background folder " + o.folder.string() + " does not exist");
  for (const auto& e : fs::recursive_directory_iterator(o.folder)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".jpg" || ext == ".jpeg" || ext == ".png") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) throw UsageError("background folder " + o.folder.string() + " has no images");
  return out;
}

namespace {

cv::Mat NoiseBackground(cv::Size size, Rng& rng) {
  cv::Mat out(size, CV_32FC3, cv::Scalar(0, 0, 0));
  for (int octave = 0; octave < 3; ++octave) {
    const int g = 3 << octave;
    cv::Mat grid(g, g, CV_32FC3);
    for (int i = 0; i < g * g; ++i) {
      // Last channel first (random.h, "Order of draws").
      const auto c2 = rng.Uniform(), c1 = rng.Uniform(), c0 = rng.Uniform();
      grid.at<cv::Vec3f>(i) = cv::Vec3f(c0, c1, c2);
    }
    cv::Mat up;
    cv::resize(grid, up, size, 0, 0, cv::INTER_CUBIC);
    out += up * (1.0 / (1 << octave));
  }
  cv::Mat bytes;
  out.convertTo(bytes, CV_8UC3, 255.0 / 1.75);
  return bytes;
}

cv::Mat CoverCrop(const cv::Mat& img, cv::Size size) {
  const double s = std::max(static_cast<double>(size.width) / img.cols,
                            static_cast<double>(size.height) / img.rows);
  cv::Mat r;
  cv::resize(img, r,
             cv::Size(std::max(size.width, static_cast<int>(std::ceil(img.cols * s))),
                      std::max(size.height, static_cast<int>(std::ceil(img.rows * s)))),
             0, 0, cv::INTER_AREA);
  const int x = (r.cols - size.width) / 2, y = (r.rows - size.height) / 2;
  return r(cv::Rect(x, y, size.width, size.height)).clone();
}

}  // namespace

cv::Mat ApplyBackground(const cv::Mat& rgba, const BackgroundOptions& o,
                        const std::vector<fs::path>& images, Rng& rng) {
  if (o.kind == BackgroundOptions::Kind::kTransparent) return rgba;
  cv::Mat bg;  // RGB
  if (o.kind == BackgroundOptions::Kind::kColor) {
    bg = cv::Mat(rgba.size(), CV_8UC3, cv::Scalar(o.color[0], o.color[1], o.color[2]));
  } else if (o.kind == BackgroundOptions::Kind::kNoise) {
    bg = NoiseBackground(rgba.size(), rng);
  } else {
    const fs::path& p = images.at(rng.Below(images.size()));
    const cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw IoError(p.string() + ": cannot decode background image");
    cv::cvtColor(CoverCrop(img, rgba.size()), bg, cv::COLOR_BGR2RGB);
  }
  std::vector<cv::Mat> ch;
  cv::split(rgba, ch);
  cv::Mat a;
  ch[3].convertTo(a, CV_32F, 1.0 / 255);
  cv::GaussianBlur(a, a, cv::Size(3, 3), 0);
  cv::Mat out(rgba.size(), CV_8UC4);
  for (int y = 0; y < rgba.rows; ++y)
    for (int x = 0; x < rgba.cols; ++x) {
      const cv::Vec4b f = rgba.at<cv::Vec4b>(y, x);
      const cv::Vec3b b = bg.at<cv::Vec3b>(y, x);
      const float w = a.at<float>(y, x);
      cv::Vec4b o4;
      for (int c = 0; c < 3; ++c) o4[c] = cv::saturate_cast<uint8_t>(w * f[c] + (1 - w) * b[c]);
      o4[3] = 255;
      out.at<cv::Vec4b>(y, x) = o4;
    }
  return out;
}

}  // namespace grop::render
