#include "capture_test_util.h"

#include <cstdio>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/files.h"
#include "grop/json_fields.h"
#include "renderers/procedural.h"
#include "renderers/renderer.h"

namespace grop::pairs::testing {

namespace fs = std::filesystem;

namespace {

// World-to-camera rotation of a camera at `c` looking at the origin, world z up, then rolled.
Mat3 LookAtOrigin(const Vec3& c, double roll) {
  const Vec3 z = (-c).normalized();
  const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
  const Vec3 y = z.cross(x);
  Mat3 r;
  r.row(0) = x;
  r.row(1) = y;
  r.row(2) = z;
  return RotZ(roll) * r;
}

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

template <typename T>
void Put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// COLMAP's camera: PINHOLE (fx fy cx cy) or OPENCV (+ k1 k2 p1 p2), with cx, cy at half-integer
// pixel centres.
std::vector<double> ColmapParams(const RenderedCapture& c, const std::vector<double>& dist) {
  std::vector<double> p = {c.K(0, 0), c.K(1, 1), c.K(0, 2) + 0.5, c.K(1, 2) + 0.5};
  p.insert(p.end(), dist.begin(), dist.end());
  return p;
}

}  // namespace

RenderedCapture RenderCapture(int views, int width, int height, double distance) {
  RenderedCapture c;
  c.width = width;
  c.height = height;
  c.K << 70, 0, 0.5 * (width - 1) + 1.5, 0, 72, 0.5 * (height - 1) - 1.0, 0, 0, 1;
  auto renderer = render::CreateRenderer(render::Backend::kOsMesa, {.msaa_samples = 1});
  const render::MeshId mesh =
      renderer->Add(render::MakeProceduralObject(render::Split::kTest, 0, {.texture_size = 32}));
  for (int i = 0; i < views; ++i) {
    const double az = 2 * M_PI * i / views, el = (i % 2 ? 0.35 : -0.2);
    const Vec3 centre =
        distance * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    char name[16];
    std::snprintf(name, sizeof name, "%03d.png", i);
    c.names.push_back(name);
    c.R.push_back(LookAtOrigin(centre, 0.1 * (i - views / 2)));
    c.t.push_back(-c.R.back() * centre);
    render::RenderRequest rq;
    rq.mesh = mesh;
    rq.K = c.K;
    rq.width = width;
    rq.height = height;
    rq.R = c.R.back();
    rq.t = c.t.back();
    const render::RenderOutput out = renderer->Render(rq);
    cv::Mat bgr;
    cv::cvtColor(out.color, bgr, cv::COLOR_RGBA2BGR);
    c.images.push_back(bgr);
    c.masks.push_back(out.mask.clone());
  }
  return c;
}

cv::Mat Distort(const cv::Mat& image, const Mat3& K, const std::vector<double>& dist) {
  // For every pixel of the distorted image, the pinhole pixel it sees: cv::undistortPoints on
  // the pixel grid (OpenCV inverts the distortion iteratively), so the test's distortion does
  // not share code with the initUndistortRectifyMap the protocol uses.
  cv::Mat k(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) k.at<double>(r, col) = K(r, col);
  std::vector<cv::Point2f> px;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) px.emplace_back(x, y);
  std::vector<cv::Point2f> und;
  cv::undistortPoints(px, und, k, dist, cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-9));
  cv::Mat mx(image.size(), CV_32F), my(image.size(), CV_32F);
  for (int y = 0, i = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x, ++i) {
      mx.at<float>(y, x) = und[i].x;
      my.at<float>(y, x) = und[i].y;
    }
  cv::Mat out;
  cv::remap(image, out, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

void WriteImages(const RenderedCapture& c, const fs::path& dir, const std::vector<double>& dist) {
  fs::create_directories(dir / "images");
  for (size_t i = 0; i < c.names.size(); ++i)
    cv::imwrite((dir / "images" / c.names[i]).string(),
                dist.empty() ? c.images[i] : Distort(c.images[i], c.K, dist));
}

void WriteColmapText(const RenderedCapture& c, const fs::path& dir,
                     const std::vector<double>& dist) {
  fs::create_directories(dir);
  std::string cams =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n# Number of cameras: 1\n";
  cams += "1 ";
  cams += dist.empty() ? "PINHOLE" : "OPENCV";
  for (int side : {c.width, c.height}) cams.append(" ").append(std::to_string(side));
  for (double p : ColmapParams(c, dist)) cams.append(" ").append(Num(p));
  cams += "\n";
  WriteFileAtomic(dir / "cameras.txt", cams);
  std::string imgs =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  // Image ids in reverse name order: the lists must not depend on the file's order.
  for (size_t k = 0; k < c.names.size(); ++k) {
    const size_t i = c.names.size() - 1 - k;
    const Eigen::Quaterniond q(c.R[i]);
    imgs += std::to_string(k + 1) + " " + Num(q.w()) + " " + Num(q.x()) + " " + Num(q.y()) + " " +
            Num(q.z()) + " " + Num(c.t[i].x()) + " " + Num(c.t[i].y()) + " " + Num(c.t[i].z()) +
            " 1 " + c.names[i] + "\n";
    imgs += k % 2 ? "\n" : "10.5 20.25 -1 30.0 40.0 7\n";  // COLMAP leaves the line empty at times
  }
  WriteFileAtomic(dir / "images.txt", imgs);
}

void WriteColmapBinary(const RenderedCapture& c, const fs::path& dir,
                       const std::vector<double>& dist) {
  fs::create_directories(dir);
  std::string cams;
  Put<uint64_t>(cams, 1);
  Put<uint32_t>(cams, 1);
  Put<int32_t>(cams, dist.empty() ? 1 : 4);  // PINHOLE, OPENCV
  Put<uint64_t>(cams, c.width);
  Put<uint64_t>(cams, c.height);
  for (double p : ColmapParams(c, dist)) Put<double>(cams, p);
  WriteFileAtomic(dir / "cameras.bin", cams);
  std::string imgs;
  Put<uint64_t>(imgs, c.names.size());
  for (size_t i = 0; i < c.names.size(); ++i) {
    const Eigen::Quaterniond q(c.R[i]);
    Put<uint32_t>(imgs, static_cast<uint32_t>(10 + i));
    for (double v : {q.w(), q.x(), q.y(), q.z(), c.t[i].x(), c.t[i].y(), c.t[i].z()})
      Put<double>(imgs, v);
    Put<uint32_t>(imgs, 1);
    imgs += c.names[i];
    imgs += '\0';
    Put<uint64_t>(imgs, i % 2);  // some 2D points
    for (size_t k = 0; k < i % 2; ++k) {
      Put<double>(imgs, 1.5);
      Put<double>(imgs, 2.5);
      Put<int64_t>(imgs, -1);
    }
  }
  WriteFileAtomic(dir / "images.bin", imgs);
}

void WriteTransformsJson(const RenderedCapture& c, const fs::path& file,
                         const std::vector<double>& dist) {
  OrderedJson doc = {{"fl_x", c.K(0, 0)},     {"fl_y", c.K(1, 1)}, {"cx", c.K(0, 2) + 0.5},
                     {"cy", c.K(1, 2) + 0.5}, {"w", c.width},      {"h", c.height}};
  if (!dist.empty()) {
    doc["k1"] = dist[0];
    doc["k2"] = dist[1];
    doc["p1"] = dist[2];
    doc["p2"] = dist[3];
  }
  OrderedJson frames = OrderedJson::array();
  const Mat3 gl = CameraAxesChange(CameraAxes::kOpenCV, CameraAxes::kOpenGL);
  for (size_t i = 0; i < c.names.size(); ++i) {
    // camera-to-world with OpenGL camera axes: [R^T diag(1,-1,-1) | C].
    const Mat3 Rc2w = c.R[i].transpose() * gl;
    const Vec3 C = -c.R[i].transpose() * c.t[i];
    OrderedJson m = OrderedJson::array();
    for (int r = 0; r < 3; ++r) m.push_back({Rc2w(r, 0), Rc2w(r, 1), Rc2w(r, 2), C[r]});
    m.push_back({0, 0, 0, 1});
    frames.push_back({{"file_path", "images/" + c.names[i]}, {"transform_matrix", m}});
  }
  doc["frames"] = frames;
  WriteFileAtomic(file, doc.dump(2) + "\n");
}

}  // namespace grop::pairs::testing
