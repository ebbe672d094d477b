#include "pairs/capture_formats.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "grop/error.h"
#include "grop/json_fields.h"

namespace grop::pairs {

namespace {

struct ModelInfo {
  int id;
  const char* name;
  int params;
  bool supported;
};
// COLMAP's camera models (src/colmap/sensor/models.h), by id.
constexpr ModelInfo kColmapModels[] = {
    {0, "SIMPLE_PINHOLE", 3, true},
    {1, "PINHOLE", 4, true},
    {2, "SIMPLE_RADIAL", 4, true},
    {3, "RADIAL", 5, true},
    {4, "OPENCV", 8, true},
    {5, "OPENCV_FISHEYE", 8, false},
    {6, "FULL_OPENCV", 12, true},
    {7, "FOV", 5, false},
    {8, "SIMPLE_RADIAL_FISHEYE", 4, false},
    {9, "RADIAL_FISHEYE", 5, false},
    {10, "THIN_PRISM_FISHEYE", 12, false},
};
constexpr const char* kSupportedModels =
    "SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV";
constexpr int kMaxSide = 1 << 16;

const ModelInfo* ModelByName(std::string_view name) {
  for (const auto& m : kColmapModels)
    if (name == m.name) return &m;
  return nullptr;
}
const ModelInfo* ModelById(int64_t id) {
  for (const auto& m : kColmapModels)
    if (id == m.id) return &m;
  return nullptr;
}

// Checks the model and turns COLMAP's parameter vector into a CaptureCamera.
CaptureCamera CameraFromColmap(const ModelInfo* m, std::string_view model_text, int64_t width,
                               int64_t height, const std::vector<double>& p,
                               const std::string& file, const std::string& where) {
  if (!m)
    throw FormatError(file, where,
                      "unknown camera model \"" + Printable(model_text) +
                          "\" (supported: " + kSupportedModels + ")");
  if (!m->supported)
    throw FormatError(file, where,
                      std::string("camera model ") + m->name +
                          " is not supported (supported: " + kSupportedModels +
                          "); undistort the images with `colmap image_undistorter` and use its "
                          "PINHOLE model");
  if (static_cast<int>(p.size()) != m->params)
    throw FormatError(file, where,
                      std::string(m->name) + " has " + std::to_string(m->params) +
                          " parameters, got " + std::to_string(p.size()));
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide)
    throw FormatError(file, where,
                      "image size " + std::to_string(width) + " x " + std::to_string(height) +
                          " is not in 1.." + std::to_string(kMaxSide));
  for (double v : p)
    if (!std::isfinite(v)) throw FormatError(file, where, "a parameter is not a finite number");
  CaptureCamera c;
  c.model = m->name;
  c.width = static_cast<int>(width);
  c.height = static_cast<int>(height);
  const std::string name = m->name;
  if (name == "SIMPLE_PINHOLE" || name == "SIMPLE_RADIAL" || name == "RADIAL") {
    c.fx = c.fy = p[0];
    c.cx = p[1];
    c.cy = p[2];
    if (name == "SIMPLE_RADIAL") c.dist = {p[3], 0, 0, 0};
    if (name == "RADIAL") c.dist = {p[3], p[4], 0, 0};
  } else {
    c.fx = p[0];
    c.fy = p[1];
    c.cx = p[2];
    c.cy = p[3];
    // OPENCV: k1 k2 p1 p2; FULL_OPENCV: k1 k2 p1 p2 k3 k4 k5 k6, OpenCV's own order.
    c.dist.assign(p.begin() + 4, p.end());
  }
  if (!(c.fx > 0) || !(c.fy > 0)) throw FormatError(file, where, "focal length must be positive");
  return c;
}

Mat3 RotationFromQuaternion(double qw, double qx, double qy, double qz, const std::string& file,
                            const std::string& where) {
  const double n = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (!std::isfinite(n) || n < 1e-6)
    throw FormatError(file, where, "qvec is not a rotation (zero or not finite)");
  // COLMAP normalises qvec when it reads it; so do we.
  return Eigen::Quaterniond(qw / n, qx / n, qy / n, qz / n).toRotationMatrix();
}

void SortAndCheckFrames(CaptureModel& m, const std::string& file) {
  std::sort(m.frames.begin(), m.frames.end(),
            [](const CaptureFrame& a, const CaptureFrame& b) { return a.name < b.name; });
  for (size_t i = 1; i < m.frames.size(); ++i)
    if (m.frames[i].name == m.frames[i - 1].name)
      throw FormatError(file, m.frames[i].where,
                        "image \"" + Printable(m.frames[i].name) + "\" is listed twice");
  if (m.frames.empty()) throw FormatError(file, "", "no images");
}

// ---- COLMAP text ----
// By hand for the same reason: the format is COLMAP's Write*Text (whitespace-separated fields,
// '#' comments, an image's POINTS2D line after its pose line).

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// Lines with their 1-based numbers.
std::vector<std::pair<int, std::string_view>> Lines(std::string_view text) {
  std::vector<std::pair<int, std::string_view>> out;
  int n = 0;
  while (!text.empty()) {
    const size_t at = text.find('\n');
    out.emplace_back(++n, text.substr(0, at));
    if (at == std::string_view::npos) break;
    text.remove_prefix(at + 1);
  }
  return out;
}

bool IsSkipped(std::string_view line) {
  const auto t = Tokens(line);
  return t.empty() || t[0][0] == '#';
}

double ParseDouble(std::string_view s, const std::string& file, const std::string& where,
                   const char* what) {
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v))
    throw FormatError(file, where,
                      std::string(what) + ": \"" + Printable(s) + "\" is not a finite number");
  return v;
}

int64_t ParseInt(std::string_view s, const std::string& file, const std::string& where,
                 const char* what) {
  int64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size())
    throw FormatError(file, where,
                      std::string(what) + ": \"" + Printable(s) + "\" is not an integer");
  return v;
}

// ---- COLMAP binary ----
// Written by hand: COLMAP is no library in Debian 12 (only its program), so its readers
// (src/colmap/scene/reconstruction_io.cc, scripts/python/read_write_model.py) cannot be linked;
// this follows their layout: little-endian, camera_t and image_t uint32, model id int32, sizes
// and counts uint64, parameters double, the name NUL-terminated, 2D points 24 bytes each.

class BinaryIn {
 public:
  BinaryIn(std::string_view data, const std::string& file) : data_(data), file_(file) {}
  template <typename T>
  T Read(const std::string& where) {
    if (data_.size() - at_ < sizeof(T))
      throw FormatError(file_, where, "the file ends early (truncated)");
    T v;
    std::memcpy(&v, data_.data() + at_, sizeof(T));  // little-endian hosts only, as COLMAP
    at_ += sizeof(T);
    return v;
  }
  std::string ReadName(const std::string& where) {
    const size_t end = data_.find('\0', at_);
    if (end == std::string_view::npos)
      throw FormatError(file_, where, "the file ends inside an image name (truncated)");
    std::string s(data_.substr(at_, end - at_));
    at_ = end + 1;
    return s;
  }
  void Skip(uint64_t n, const std::string& where) {
    if (n > data_.size() - at_) throw FormatError(file_, where, "the file ends early (truncated)");
    at_ += n;
  }
  size_t Left() const { return data_.size() - at_; }

 private:
  std::string_view data_;
  std::string file_;
  size_t at_ = 0;
};

// ---- transforms.json ----

const Json* FrameOrTop(const Json& frame, const Json& top, const char* key) {
  if (frame.is_object() && frame.contains(key)) return &frame[key];
  if (top.contains(key)) return &top[key];
  return nullptr;
}

}  // namespace

bool CaptureCamera::HasDistortion() const {
  return std::any_of(dist.begin(), dist.end(), [](double d) { return d != 0; });
}

Mat3 CaptureCamera::K() const {
  Mat3 k;
  k << fx, 0, cx - 0.5, 0, fy, cy - 0.5, 0, 0, 1;
  return k;
}

void ResolveCaptureCamera(CaptureCamera& c, int w, int h, const std::string& file,
                          const std::string& where) {
  if (c.width == 0 && c.height == 0) {
    c.width = w;
    c.height = h;
  } else if (c.width != w || c.height != h) {
    throw FormatError(
        file, where,
        "the image is " + std::to_string(w) + " x " + std::to_string(h) +
            " pixels but its camera says " + std::to_string(c.width) + " x " +
            std::to_string(c.height) +
            " (resized photos need a model of the resized photos; an EXIF rotation tag is not "
            "applied)");
  }
  if (std::isnan(c.fx)) c.fx = 0.5 * c.width / std::tan(0.5 * c.angle_x);
  if (std::isnan(c.fy))
    c.fy = std::isnan(c.angle_y) ? c.fx : 0.5 * c.height / std::tan(0.5 * c.angle_y);
  if (std::isnan(c.cx)) c.cx = 0.5 * c.width;
  if (std::isnan(c.cy)) c.cy = 0.5 * c.height;
  if (!(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.fx) || !std::isfinite(c.fy))
    throw FormatError(file, where, "focal length must be positive and finite");
}

CaptureModel ParseColmapText(std::string_view cameras, const std::string& cameras_file,
                             std::string_view images, const std::string& images_file) {
  CaptureModel m;
  m.format = "colmap-text";
  std::map<int64_t, size_t> camera_index;
  for (const auto& [n, line] : Lines(cameras)) {
    if (IsSkipped(line)) continue;
    const std::string where = "line " + std::to_string(n);
    const auto t = Tokens(line);
    if (t.size() < 4)
      throw FormatError(cameras_file, where, "expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS...");
    const int64_t id = ParseInt(t[0], cameras_file, where, "CAMERA_ID");
    const std::string cwhere = where + ": camera " + std::to_string(id);
    std::vector<double> p;
    for (size_t i = 4; i < t.size(); ++i)
      p.push_back(ParseDouble(t[i], cameras_file, cwhere, "PARAMS"));
    CaptureCamera c =
        CameraFromColmap(ModelByName(t[1]), t[1], ParseInt(t[2], cameras_file, cwhere, "WIDTH"),
                         ParseInt(t[3], cameras_file, cwhere, "HEIGHT"), p, cameras_file, cwhere);
    if (!camera_index.emplace(id, m.cameras.size()).second)
      throw FormatError(cameras_file, cwhere, "camera id listed twice");
    m.cameras.push_back(std::move(c));
  }
  if (m.cameras.empty()) throw FormatError(cameras_file, "", "no cameras");
  const auto lines = Lines(images);
  for (size_t k = 0; k < lines.size(); ++k) {
    const auto& [n, line] = lines[k];
    if (IsSkipped(line)) continue;
    const std::string where = "line " + std::to_string(n);
    const auto t = Tokens(line);
    if (t.size() < 10)
      throw FormatError(images_file, where,
                        "expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    const int64_t id = ParseInt(t[0], images_file, where, "IMAGE_ID");
    // NAME: the rest of the line (COLMAP writes no spaces in names; this keeps any).
    const size_t name_at = static_cast<size_t>(t[9].data() - line.data());
    std::string_view name = line.substr(name_at);
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ' || name.back() == '\t'))
      name.remove_suffix(1);
    CaptureFrame f;
    f.name = std::string(name);
    f.where = "image " + std::to_string(id) + " (" + Printable(f.name) + ")";
    const std::string fwhere = where + ": " + f.where;
    double q[4], tv[3];
    for (int i = 0; i < 4; ++i) q[i] = ParseDouble(t[1 + i], images_file, fwhere, "QVEC");
    for (int i = 0; i < 3; ++i) tv[i] = ParseDouble(t[5 + i], images_file, fwhere, "TVEC");
    const int64_t cam = ParseInt(t[8], images_file, fwhere, "CAMERA_ID");
    const auto it = camera_index.find(cam);
    if (it == camera_index.end())
      throw FormatError(images_file, fwhere,
                        "camera " + std::to_string(cam) + " is not in " + cameras_file);
    f.camera = it->second;
    f.R = RotationFromQuaternion(q[0], q[1], q[2], q[3], images_file, fwhere);
    f.center = -f.R.transpose() * Vec3(tv[0], tv[1], tv[2]);
    f.where = fwhere;
    m.frames.push_back(std::move(f));
    ++k;  // the POINTS2D line that follows every image line (possibly empty)
  }
  SortAndCheckFrames(m, images_file);
  return m;
}

CaptureModel ParseColmapBinary(std::string_view cameras, const std::string& cameras_file,
                               std::string_view images, const std::string& images_file) {
  CaptureModel m;
  m.format = "colmap-binary";
  std::map<uint32_t, size_t> camera_index;
  BinaryIn cin(cameras, cameras_file);
  const uint64_t ncam = cin.Read<uint64_t>("the camera count");
  // Each camera takes at least 24 bytes: a count beyond that is a broken file, not an allocation.
  if (ncam == 0 || ncam > cin.Left() / 24)
    throw FormatError(cameras_file, "",
                      "camera count " + std::to_string(ncam) + " does not fit the file's " +
                          std::to_string(cameras.size()) + " bytes");
  for (uint64_t i = 0; i < ncam; ++i) {
    const std::string where = "camera #" + std::to_string(i);
    const uint32_t id = cin.Read<uint32_t>(where);
    const std::string cwhere = "camera " + std::to_string(id);
    const int32_t model_id = cin.Read<int32_t>(cwhere);
    const uint64_t w = cin.Read<uint64_t>(cwhere), h = cin.Read<uint64_t>(cwhere);
    const ModelInfo* info = ModelById(model_id);
    if (!info)
      throw FormatError(cameras_file, cwhere,
                        "unknown camera model id " + std::to_string(model_id) +
                            " (supported: " + kSupportedModels + ")");
    // An unsupported model is said as such, not as a file too short for its parameters.
    if (!info->supported) CameraFromColmap(info, info->name, 1, 1, {}, cameras_file, cwhere);
    std::vector<double> p(info->params);
    for (double& v : p) v = cin.Read<double>(cwhere);
    const auto side = [](uint64_t v) {
      return static_cast<int64_t>(std::min<uint64_t>(v, uint64_t{1} << 40));
    };
    CaptureCamera c = CameraFromColmap(info, info->name, side(w), side(h), p, cameras_file, cwhere);
    if (!camera_index.emplace(id, m.cameras.size()).second)
      throw FormatError(cameras_file, cwhere, "camera id listed twice");
    m.cameras.push_back(std::move(c));
  }
  BinaryIn in(images, images_file);
  const uint64_t nimg = in.Read<uint64_t>("the image count");
  // Each image takes at least 73 bytes (ids, qvec, tvec, an empty name, the point count).
  if (nimg > in.Left() / 73)
    throw FormatError(images_file, "",
                      "image count " + std::to_string(nimg) + " does not fit the file's " +
                          std::to_string(images.size()) + " bytes");
  for (uint64_t i = 0; i < nimg; ++i) {
    std::string where = "image #" + std::to_string(i);
    const uint32_t id = in.Read<uint32_t>(where);
    where = "image " + std::to_string(id);
    double q[4], tv[3];
    for (double& v : q) v = in.Read<double>(where);
    for (double& v : tv) v = in.Read<double>(where);
    const uint32_t cam = in.Read<uint32_t>(where);
    CaptureFrame f;
    f.name = in.ReadName(where);
    f.where = where + " (" + Printable(f.name) + ")";
    const uint64_t npoints = in.Read<uint64_t>(f.where);
    if (npoints > in.Left() / 24)
      throw FormatError(images_file, f.where, "the file ends inside its 2D points (truncated)");
    in.Skip(npoints * 24, f.where);
    for (double v : q)
      if (!std::isfinite(v)) throw FormatError(images_file, f.where, "qvec is not finite");
    for (double v : tv)
      if (!std::isfinite(v)) throw FormatError(images_file, f.where, "tvec is not finite");
    const auto it = camera_index.find(cam);
    if (it == camera_index.end())
      throw FormatError(images_file, f.where,
                        "camera " + std::to_string(cam) + " is not in " + cameras_file);
    f.camera = it->second;
    f.R = RotationFromQuaternion(q[0], q[1], q[2], q[3], images_file, f.where);
    f.center = -f.R.transpose() * Vec3(tv[0], tv[1], tv[2]);
    m.frames.push_back(std::move(f));
  }
  if (in.Left() != 0)
    throw FormatError(images_file, "",
                      std::to_string(in.Left()) +
                          " bytes after the last image (not a COLMAP "
                          "images.bin?)");
  SortAndCheckFrames(m, images_file);
  return m;
}

CaptureModel ParseTransformsJson(std::string_view text, const std::string& file) {
  JsonIn in(file);
  const Json doc = in.Parse(text);
  in.Object(doc, "");
  const Json& frames = in.Array(in.Get(doc, "frames", ""), "frames");
  CaptureModel m;
  m.format = "nerf-transforms";
  for (size_t i = 0; i < frames.size(); ++i) {
    const std::string path = "frames[" + std::to_string(i) + "]";
    const Json& fr = in.Object(frames[i], path);
    CaptureFrame f;
    f.name = in.String(in.Get(fr, "file_path", path), path + ".file_path");
    if (f.name.empty()) in.Fail(path + ".file_path", "is empty");
    f.where = path + " (" + Printable(f.name) + ")";
    f.name = std::filesystem::path(f.name).lexically_normal().generic_string();
    if (const Json* mp = in.Find(fr, "mask_path", path))
      f.mask = std::filesystem::path(in.String(*mp, path + ".mask_path"))
                   .lexically_normal()
                   .generic_string();
    // The intrinsics: the frame's own, else the file's.
    CaptureCamera c;
    const auto number = [&](const char* key, double* out) {
      const Json* v = FrameOrTop(fr, doc, key);
      if (!v) return false;
      *out = in.Number(*v, fr.contains(key) ? path + "." + key : std::string(key));
      return true;
    };
    std::string model = "OPENCV";
    if (const Json* cm = FrameOrTop(fr, doc, "camera_model")) {
      model = in.String(*cm, "camera_model");
      if (model != "OPENCV" && model != "PINHOLE" && model != "SIMPLE_PINHOLE")
        throw FormatError(file, f.where,
                          "camera_model \"" + Printable(model) +
                              "\" is not supported (supported: OPENCV, PINHOLE, SIMPLE_PINHOLE)");
    }
    number("fl_x", &c.fx);
    number("fl_y", &c.fy);
    number("cx", &c.cx);
    number("cy", &c.cy);
    number("camera_angle_x", &c.angle_x);
    number("camera_angle_y", &c.angle_y);
    if (std::isnan(c.fx) && std::isnan(c.angle_x))
      throw FormatError(file, f.where,
                        "no intrinsics: the file and the frame give neither fl_x nor "
                        "camera_angle_x");
    for (double a : {c.angle_x, c.angle_y})
      if (!std::isnan(a) && !(a > 0 && a < M_PI))
        throw FormatError(file, f.where, "camera_angle_x/y must be in (0, pi) radians");
    double wh[2] = {0, 0};
    const bool has_w = number("w", &wh[0]), has_h = number("h", &wh[1]);
    if (has_w != has_h) throw FormatError(file, f.where, "w and h must be given together");
    if (has_w) {
      for (double v : wh)
        if (!(v >= 1 && v <= kMaxSide && v == std::floor(v)))
          throw FormatError(file, f.where,
                            "w and h must be whole numbers in 1.." + std::to_string(kMaxSide));
      c.width = static_cast<int>(wh[0]);
      c.height = static_cast<int>(wh[1]);
    }
    double k1 = 0, k2 = 0, k3 = 0, k4 = 0, p1 = 0, p2 = 0;
    number("k1", &k1);
    number("k2", &k2);
    number("k3", &k3);
    number("k4", &k4);
    number("p1", &p1);
    number("p2", &p2);
    // instant-ngp and nerfstudio write k1, k2, p1, p2 and sometimes k3 (OpenCV's r^6 term) for
    // their OPENCV model; k4 appears only with their fisheye model.
    if (k4 != 0)
      throw FormatError(file, f.where, "k4 is a fisheye coefficient; fisheye is not supported");
    if (model != "OPENCV" && (k1 || k2 || k3 || p1 || p2))
      throw FormatError(file, f.where, "camera_model " + model + " takes no distortion");
    c.model = model;
    c.dist = {k1, k2, p1, p2};
    if (k3 != 0) c.dist.push_back(k3);
    if (!std::isnan(c.fx) && !(c.fx > 0)) in.Fail(path, "fl_x must be positive");
    if (!std::isnan(c.fy) && !(c.fy > 0)) in.Fail(path, "fl_y must be positive");
    // The pose: camera-to-world, OpenGL camera axes.
    const Json& tm = in.Array(in.Get(fr, "transform_matrix", path), path + ".transform_matrix");
    if (tm.size() != 4)
      throw FormatError(file, f.where, "transform_matrix must be 4 rows of 4 numbers");
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r) {
      const auto row = in.Numbers(tm[r], 4, path + ".transform_matrix[" + std::to_string(r) + "]");
      for (int k = 0; k < 4; ++k) M(r, k) = row[k];
    }
    const Mat3 B = M.topLeftCorner<3, 3>();
    std::string why;
    if (!IsRotation(B, 1e-4, &why) ||
        (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
      throw FormatError(file, f.where,
                        "transform_matrix is not a rigid motion (" +
                            (why.empty() ? std::string("last row is not 0 0 0 1") : why) + ")");
    f.R =
        CameraAxesChange(CameraAxes::kOpenGL, CameraAxes::kOpenCV) * NearestRotation(B).transpose();
    f.center = M.topRightCorner<3, 1>();
    f.camera = m.cameras.size();
    m.cameras.push_back(std::move(c));
    m.frames.push_back(std::move(f));
  }
  SortAndCheckFrames(m, file);
  return m;
}

}  // namespace grop::pairs
