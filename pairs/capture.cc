#include "pairs/capture.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/random.h"
#include "grop/sha256.h"

namespace grop::pairs {

namespace fs = std::filesystem;

namespace {

constexpr const char* kManifestFormat = "grop-undistorted";
constexpr int kManifestVersion = 1;

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}
bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

Json Vec3Json(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

// One frame after everything was read and checked.
struct View {
  const CaptureFrame* frame = nullptr;
  CaptureCamera camera;
  fs::path image;  // the source image (absolute or under root)
  fs::path mask;   // "" without masks
  bool undistort = false;
  std::optional<Box> box;  // the region's box (clipped); nullopt: skipped
  std::string skip_why;
  cv::Mat undistorted_mask;  // kept to write it when the view is used
};

// The region as a record and as a function of a view.
struct Region {
  std::string kind;  // "sphere", "box", "masks"
  Vec3 center = Vec3::Zero();
  double radius = 0;
  std::array<double, 6> box{};
  Json record;
};

fs::path Under(const fs::path& root, const fs::path& p) {
  return p.is_absolute() ? p : root / p;
}

std::string RelativeTo(const fs::path& p, const fs::path& root) {
  return fs::absolute(p)
      .lexically_normal()
      .lexically_relative(fs::absolute(root).lexically_normal())
      .generic_string();
}

// COLMAP's folder of a model, or "" when `dir` holds none.
std::string ColmapKind(const fs::path& dir) {
  if (IsFile(dir / "cameras.bin") && IsFile(dir / "images.bin")) return "colmap-binary";
  if (IsFile(dir / "cameras.txt") && IsFile(dir / "images.txt")) return "colmap-text";
  return "";
}

LoadedCaptureModel LoadColmap(const fs::path& dir) {
  LoadedCaptureModel out;
  out.path = dir;
  const std::string kind = ColmapKind(dir);
  if (kind == "colmap-binary") {
    out.file = dir / "images.bin";
    out.model = ParseColmapBinary(ReadFile(dir / "cameras.bin"), (dir / "cameras.bin").string(),
                                  ReadFile(out.file), out.file.string());
  } else {
    out.file = dir / "images.txt";
    out.model = ParseColmapText(ReadFile(dir / "cameras.txt"), (dir / "cameras.txt").string(),
                                ReadFile(out.file), out.file.string());
  }
  return out;
}

// The image of a frame: COLMAP names under root/images (else root); transforms.json's paths under
// its folder, with .png or .jpg added to an extension-less path that does not exist.
fs::path FrameImage(const LoadedCaptureModel& m, const fs::path& root, const CaptureFrame& f) {
  if (m.model.format == "nerf-transforms") {
    const fs::path p = Under(m.path.parent_path(), f.name);
    if (!IsFile(p) && p.extension().empty())
      for (const char* ext : {".png", ".jpg"})
        if (IsFile(fs::path(p.string() + ext))) return p.string() + ext;
    return p;
  }
  return IsDir(root / "images") ? root / "images" / f.name : root / f.name;
}

fs::path FrameMask(const LoadedCaptureModel& m, const fs::path& root, const CaptureFrame& f) {
  if (m.model.format == "nerf-transforms")
    return f.mask.empty() ? fs::path() : Under(m.path.parent_path(), f.mask);
  const fs::path colmap_style = root / "masks" / (f.name + ".png");
  if (IsFile(colmap_style)) return colmap_style;
  return (root / "masks" / f.name).replace_extension(".png");
}

cv::Mat ReadImage(const fs::path& p, int flags, const std::string& file, const std::string& where,
                  const char* what) {
  if (!IsFile(p))
    throw FormatError(file, where,
                      std::string(what) + " " + Printable(p.string()) + " is missing");
  cv::Mat m = cv::imread(p.string(), flags);
  if (m.empty())
    throw FormatError(
        file, where, std::string(what) + " " + Printable(p.string()) + " is not a readable image");
  return m;
}

// The box of a world-axis box in a view: its 8 corners projected; nullopt when one is behind the
// camera plane.
std::optional<Box> ProjectBox(const Mat3& K, const Mat3& R, const Vec3& C,
                              const std::array<double, 6>& b) {
  double u0 = INFINITY, v0 = INFINITY, u1 = -INFINITY, v1 = -INFINITY;
  for (int i = 0; i < 8; ++i) {
    const Vec3 X(b[(i & 1) ? 3 : 0], b[(i & 2) ? 4 : 1], b[(i & 4) ? 5 : 2]);
    const Vec3 x = R * (X - C);
    if (!(x.z() > 1e-12 * (1 + x.norm()))) return std::nullopt;
    const Vec3 p = K * x;
    u0 = std::min(u0, p.x() / p.z());
    u1 = std::max(u1, p.x() / p.z());
    v0 = std::min(v0, p.y() / p.z());
    v1 = std::max(v1, p.y() / p.z());
  }
  return Box{u0 + 0.5, v0 + 0.5, u1 - u0, v1 - v0};
}

// A frame's name as a path inside the cache: no root, ".." and "." components replaced, so that
// a name like "../x.jpg" or "/data/x.jpg" cannot write outside CACHE/undistorted/.
fs::path InsideCache(const std::string& name) {
  fs::path out;
  for (const fs::path& part : fs::path(name).relative_path()) {
    if (part == ".") continue;
    out /= part == ".." ? fs::path("__") : part;
  }
  return out.empty() ? fs::path("_") : out;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string CameraKey(const CaptureCamera& c) {
  Json j = {{"K", JsonFromMat3(c.K())}, {"dist", c.dist}, {"size", {c.width, c.height}}};
  return CanonicalJson(j);
}

}  // namespace

void CaptureOptions::Check() const {
  if (root.empty()) throw UsageError("--root is required for protocol capture");
  if (center && !center->allFinite()) throw UsageError("--region-center: not finite numbers");
  if (!(radius >= 0) || !std::isfinite(radius))
    throw UsageError("--region-radius must be a positive number");
  if (radius > 0 && !center)
    throw UsageError(
        "--region-radius needs --region-center (the default centre takes the "
        "default radius unless one is given with it)");
  if (box) {
    if (center) throw UsageError("--region-box and --region-center exclude each other");
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite((*box)[i]) || !std::isfinite((*box)[i + 3]) ||
          !((*box)[i] < (*box)[i + 3]))
        throw UsageError("--region-box X0,Y0,Z0,X1,Y1,Z1 needs X0 < X1, Y0 < Y1, Z0 < Z1");
  }
  if (!(min_inside > 0 && min_inside <= 1)) throw UsageError("--min-inside must be in (0, 1]");
  if (max_pairs < 1) throw UsageError("--pairs must be positive");
  if (!(max_angle_deg > 0 && max_angle_deg <= 180))
    throw UsageError("--max-angle must be in (0, 180]");
}

LoadedCaptureModel LoadCaptureModel(const fs::path& root, const fs::path& model) {
  if (!IsDir(root)) throw UsageError("--root " + Printable(root.string()) + ": no such folder");
  if (!model.empty()) {
    const fs::path p = Under(root, model);
    if (IsDir(p)) {
      if (ColmapKind(p).empty())
        throw UsageError("--model " + Printable(p.string()) +
                         ": holds no COLMAP model (cameras.bin + images.bin or cameras.txt + "
                         "images.txt)");
      return LoadColmap(p);
    }
    if (!IsFile(p))
      throw UsageError("--model " + Printable(p.string()) + ": no such file or folder");
    if (p.filename() == "cameras.txt" || p.filename() == "images.txt" ||
        p.filename() == "cameras.bin" || p.filename() == "images.bin")
      return LoadColmap(p.parent_path());
    LoadedCaptureModel out;
    out.path = out.file = p;
    out.model = ParseTransformsJson(ReadFile(p), p.string());
    return out;
  }
  if (IsFile(root / "transforms.json")) return LoadCaptureModel(root, "transforms.json");
  for (const fs::path& dir :
       {root / "sparse" / "0", root / "sparse", root / "colmap" / "sparse" / "0", root})
    if (!ColmapKind(dir).empty()) return LoadColmap(dir);
  throw UsageError("--root " + Printable(root.string()) +
                   ": no capture found (transforms.json, or a COLMAP model: cameras + images, "
                   ".bin or .txt, in sparse/0/, sparse/, colmap/sparse/0/ or the folder itself)");
}

namespace {

// For every pixel of the pinhole image, where it is in the distorted one.
std::pair<cv::Mat, cv::Mat> UndistortMaps(const CaptureCamera& camera, cv::Size size) {
  cv::Mat K(3, 3, CV_64F);
  const Mat3 k = camera.K();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = k(r, c);
  cv::Mat map1, map2;
  cv::initUndistortRectifyMap(K, camera.dist, cv::noArray(), K, size, CV_32FC1, map1, map2);
  return {map1, map2};
}

cv::Mat Remap(const cv::Mat& image, const std::pair<cv::Mat, cv::Mat>& maps, int interpolation) {
  cv::Mat out;
  cv::remap(image, out, maps.first, maps.second, interpolation, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  return out;
}

}  // namespace

cv::Mat UndistortImage(const cv::Mat& image, const CaptureCamera& camera, int interpolation) {
  return Remap(image, UndistortMaps(camera, image.size()), interpolation);
}

Vec3 NearestPointToAxes(const std::vector<Mat3>& R, const std::vector<Vec3>& centers,
                        const std::string& file) {
  // Minimises sum_i |(I - d_i d_i^T)(p - C_i)|^2 over p, d_i the optical axis in the world.
  Mat3 A = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  for (size_t i = 0; i < R.size(); ++i) {
    const Vec3 d = R[i].transpose() * Vec3::UnitZ();
    const Mat3 P = Mat3::Identity() - d * d.transpose();
    A += P;
    b += P * centers[i];
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(A);
  if (R.size() < 2 || !(eig.eigenvalues()(0) > 1e-3 * eig.eigenvalues()(2)))
    throw FormatError(file, "",
                      "the cameras' optical axes are (nearly) parallel, so no point is nearest "
                      "to all of them: give the object's place with --region-center X,Y,Z "
                      "(and --region-radius) or --region-box");
  return A.ldlt().solve(b);
}

std::optional<Box> ProjectSphere(const Mat3& K, const Mat3& R, const Vec3& C, const Vec3& center,
                                 double radius) {
  // By hand: OpenCV projects points, not a sphere's outline, and sampling the sphere's surface
  // would give a box a little too small.
  const Vec3 s = R * (center - C);  // the centre in the camera
  if (!(s.z() > radius * (1 + 1e-9))) return std::nullopt;
  // The outline's dual conic K (s s^T - r^2 I) K^T; the image line l is tangent to the outline
  // when l^T C* l = 0, which for the vertical lines u = x and horizontal lines v = y is a
  // quadratic in x (y).
  const Mat3 Cs = K * (s * s.transpose() - radius * radius * Mat3::Identity()) * K.transpose();
  const auto tangents = [&](int a) {
    const double c22 = Cs(2, 2), c2a = Cs(a, 2), caa = Cs(a, a);
    const double disc = std::sqrt(std::max(0.0, c2a * c2a - caa * c22));
    return std::pair{(c2a - disc) / c22, (c2a + disc) / c22};
  };
  const auto [u0, u1] = tangents(0);
  const auto [v0, v1] = tangents(1);
  return Box{u0 + 0.5, v0 + 0.5, u1 - u0, v1 - v0};
}

PairList MakeCapturePairs(const CaptureOptions& o) {
  o.Check();
  const fs::path root = o.root;
  const LoadedCaptureModel lm = LoadCaptureModel(root, o.model);
  const std::string file = lm.file.string();
  const fs::path cache = o.cache.empty() ? root / "grop" : o.cache;
  std::string object = o.object;
  if (object.empty()) object = fs::absolute(root).lexically_normal().filename().string();
  if (object.empty() || object == "." || object == "..") object = "capture";

  // 1. Read and check every frame: image, size, camera, mask. Nothing is written yet.
  std::vector<View> views(lm.model.frames.size());
  bool any_mask = false;
  for (size_t i = 0; i < views.size(); ++i) {
    View& v = views[i];
    const CaptureFrame& f = lm.model.frames[i];
    v.frame = &f;
    v.camera = lm.model.cameras[f.camera];
    v.image = FrameImage(lm, root, f);
    const cv::Mat img = ReadImage(v.image, cv::IMREAD_UNCHANGED, file, f.where, "image");
    ResolveCaptureCamera(v.camera, img.cols, img.rows, file, f.where);
    v.undistort = v.camera.HasDistortion();
    if (o.use_masks) {
      const fs::path mask = FrameMask(lm, root, f);
      if (!mask.empty() && (lm.model.format == "nerf-transforms" || IsDir(root / "masks"))) {
        if (!IsFile(mask))
          throw FormatError(file, f.where,
                            "mask " + Printable(mask.string()) +
                                " is missing (every frame needs a mask, or use --no-masks)");
        v.mask = mask;
        any_mask = true;
      }
    }
  }
  if (any_mask)
    for (const View& v : views)
      if (v.mask.empty())
        throw FormatError(file, v.frame->where,
                          "has no mask_path while other frames have one (every frame needs a "
                          "mask, or use --no-masks)");

  // 2. The region.
  Region region;
  const bool masks_region = any_mask && !o.box && !o.center;
  if (o.box) {
    region.kind = "box";
    region.box = *o.box;
    region.record = {{"kind", "box"},
                     {"min", {(*o.box)[0], (*o.box)[1], (*o.box)[2]}},
                     {"max", {(*o.box)[3], (*o.box)[4], (*o.box)[5]}},
                     {"from", "--region-box"}};
  } else if (masks_region) {
    region.kind = "masks";
    region.record = {{"kind", "masks"},
                     {"from", lm.model.format == "nerf-transforms" ? "mask_path of every frame"
                                                                   : "masks/ of the root"}};
  } else {
    region.kind = "sphere";
    std::vector<Mat3> R;
    std::vector<Vec3> C;
    for (const View& v : views) {
      R.push_back(v.frame->R);
      C.push_back(v.frame->center);
    }
    region.center = o.center ? *o.center : NearestPointToAxes(R, C, file);
    region.radius = o.radius;
    if (region.radius == 0) {
      std::vector<double> r;
      for (const View& v : views) {
        const double d = (v.frame->center - region.center).norm();
        const double tan_half =
            std::min(0.5 * v.camera.width / v.camera.fx, 0.5 * v.camera.height / v.camera.fy);
        r.push_back(d * std::sin(std::atan(0.5 * tan_half)));
      }
      region.radius = Median(r);
      if (!(region.radius > 0))
        throw FormatError(file, "",
                          "the default region has no size (the cameras sit at its centre): give "
                          "--region-radius");
    }
    region.record = {
        {"kind", "sphere"},
        {"center", Vec3Json(region.center)},
        {"radius", region.radius},
        {"from", std::string(o.center ? "--region-center" : "the point nearest the optical axes") +
                     (o.radius > 0 ? ", --region-radius"
                                   : ", radius: outline spans half the smaller side in the "
                                     "median view")}};
  }

  // 3. Each view's box; the views where it falls mostly outside are skipped.
  Json skipped = Json::array();
  for (View& v : views) {
    const Mat3 K = v.camera.K();
    std::optional<Box> raw;
    if (region.kind == "masks") {
      cv::Mat m = ReadImage(v.mask, cv::IMREAD_GRAYSCALE, file, v.frame->where, "mask");
      if (m.cols != v.camera.width || m.rows != v.camera.height)
        throw FormatError(file, v.frame->where,
                          "mask " + Printable(v.mask.string()) + " is " + std::to_string(m.cols) +
                              " x " + std::to_string(m.rows) + ", its image " +
                              std::to_string(v.camera.width) + " x " +
                              std::to_string(v.camera.height));
      if (v.undistort) m = UndistortImage(m, v.camera, cv::INTER_NEAREST);
      v.undistorted_mask = m;
      raw = MaskBoundingBox(m);
      if (!raw) v.skip_why = "empty mask";
    } else {
      raw = region.kind == "box"
                ? ProjectBox(K, v.frame->R, v.frame->center, region.box)
                : ProjectSphere(K, v.frame->R, v.frame->center, region.center, region.radius);
      if (!raw) {
        v.skip_why = "the region reaches behind the camera";
      } else {
        const Box in = ClipBox(*raw, v.camera.width, v.camera.height);
        if (in.w * in.h < o.min_inside * raw->w * raw->h) {
          v.skip_why = "the region falls mostly outside the image";
          raw.reset();
        }
      }
    }
    if (raw) {
      v.box = ClipBox(*raw, v.camera.width, v.camera.height);
    } else {
      skipped.push_back({{"image", v.frame->name}, {"why", v.skip_why}});
    }
  }
  std::vector<const View*> usable;
  for (const View& v : views)
    if (v.box) usable.push_back(&v);
  if (usable.empty()) {
    const std::string what = "the region (" + region.record.at("kind").get<std::string>() +
                             ") falls outside every view, e.g. " + views[0].frame->where + ": " +
                             views[0].skip_why;
    if (o.box || o.center) throw UsageError(file + ": " + what);
    throw FormatError(file, "",
                      what + (masks_region ? "" : "; give --region-center or --region-box"));
  }

  // 4. The pairs, by the shared rules.
  std::vector<Mat3> rotations;
  for (const View* v : usable) rotations.push_back(v->frame->R);
  const auto cand = PairsBelowAngle(rotations, o.max_angle_deg, /*self_pairs=*/false);
  if (cand.empty()) {
    char angle[32];
    std::snprintf(angle, sizeof angle, "%g", o.max_angle_deg);
    const std::string what = "no two usable views (" + std::to_string(usable.size()) + " of " +
                             std::to_string(views.size()) + ", " + std::to_string(skipped.size()) +
                             " skipped) are less than " + angle + " degrees apart";
    // A region or an angle the user chose is a usage error; the defaults failing, the capture's.
    if (o.box || o.center || o.max_angle_deg != CaptureOptions().max_angle_deg)
      throw UsageError(file + ": " + what);
    throw FormatError(file, "", what);
  }
  if (o.exact && cand.size() < static_cast<size_t>(o.max_pairs))
    throw UsageError(file + ": " + std::to_string(o.max_pairs) + " pairs were asked for but only " +
                     std::to_string(cand.size()) + " exist");
  const size_t k = std::min(cand.size(), static_cast<size_t>(o.max_pairs));
  Rng rng(o.seed, "capture/draw/" + object);
  const std::vector<size_t> drawn = DrawIndices(cand.size(), k, rng);

  // 5. The list's views (undistorted ones under the cache).
  std::map<const View*, DatasetView> dv;
  std::set<std::string> outputs;
  for (const View* v : usable) {
    DatasetView d;
    d.object = object;
    d.key = v->frame->name;
    if (v->undistort) {
      // NAME.png stays NAME.png; other names get .png appended (IMG_1.jpg.png, as COLMAP names
      // masks), so that IMG_1.jpg and IMG_1.png stay apart.
      fs::path name = InsideCache(v->frame->name);
      if (name.extension() != ".png") name += ".png";
      if (!outputs.insert(name.generic_string()).second)
        throw FormatError(file, v->frame->where,
                          "another frame's undistorted image would also be undistorted/" +
                              Printable(name.generic_string()) + "; rename one of the images");
      d.image = RelativeTo(cache / "undistorted" / name, root);
      if (!v->mask.empty()) d.mask = RelativeTo(cache / "undistorted-masks" / name, root);
    } else {
      d.image = RelativeTo(v->image, root);
      if (!v->mask.empty()) d.mask = RelativeTo(v->mask, root);
    }
    d.K = v->camera.K();
    d.R = v->frame->R;
    d.t = -v->frame->R * v->frame->center;
    d.width = v->camera.width;
    d.height = v->camera.height;
    dv[v] = d;
  }

  PairList list;
  list.name = o.name.empty() ? "capture-" + object : o.name;
  list.dataset = {{"kind", "capture"},
                  {"root", root.string()},
                  {"format", lm.model.format},
                  {"model", RelativeTo(lm.path, root)}};
  list.averaging = Averaging::kPooled;
  int undistorted = 0;
  for (const View* v : usable) undistorted += v->undistort;
  list.protocol = {{"name", "capture"},
                   {"source", {{"format", lm.model.format}, {"model", RelativeTo(lm.path, root)}}},
                   {"region", region.record},
                   {"min_inside", o.min_inside},
                   {"seed", o.seed},
                   {"max_angle_deg", o.max_angle_deg},
                   {"angle_for_selection", "full rotations"},
                   {"self_pairs", false},
                   {"max_pairs", o.max_pairs},
                   {"candidates", cand.size()},
                   {"views", views.size()},
                   {"usable_views", usable.size()},
                   {"skipped_views", skipped},
                   {"undistorted_views", undistorted},
                   {"box", region.kind == "masks"
                               ? "the mask's bounding box (after undistortion), squared, clipped"
                               : "the region's projected outline, clipped, squared, clipped"},
                   {"jitter", o.jitter},
                   {"crop_size", o.crop_size}};
  for (size_t idx : drawn) {
    const View* r = usable[cand[idx].first];
    const View* q = usable[cand[idx].second];
    Pair p;
    p.id = object + ":" + r->frame->name + ":" + q->frame->name;
    p.object = object;
    p.reference = MakePairView(dv[r], *r->box);
    p.query = MakePairView(dv[q], *q->box);
    for (auto [view, v] : {std::pair{&p.reference, r}, std::pair{&p.query, q}})
      if (v->undistort) view->extra["source_image"] = RelativeTo(v->image, root);
    FinalizePair(p);
    JitterPair(p, o.jitter, o.seed);
    list.pairs.push_back(std::move(p));
  }
  list.Reindex();

  // 6. Write the undistorted images the list names (reusing what an earlier run wrote).
  if (undistorted > 0) {
    const fs::path manifest_path = cache / "undistorted.json";
    Json manifest = Json::object();
    if (IsFile(manifest_path)) {
      try {
        const Json old = Json::parse(ReadFile(manifest_path));
        if (old.value("format", "") == kManifestFormat &&
            old.value("version", 0) == kManifestVersion && old.contains("images") &&
            old["images"].is_object())
          manifest = old["images"];
      } catch (const std::exception&) {
        manifest = Json::object();  // an unreadable record: everything is made again
      }
    }
    Json images = Json::object();
    // The maps of each camera, made once (a COLMAP capture usually has one camera).
    std::map<std::string, std::pair<cv::Mat, cv::Mat>> maps;
    const auto undistort = [&](const cv::Mat& img, const CaptureCamera& c, int interpolation) {
      auto it = maps.find(CameraKey(c));
      if (it == maps.end())
        it = maps.emplace(CameraKey(c), UndistortMaps(c, cv::Size(c.width, c.height))).first;
      return Remap(img, it->second, interpolation);
    };
    for (const View* v : usable) {
      if (!v->undistort) continue;
      const DatasetView& d = dv[v];
      const std::string source = ReadFile(v->image);
      Json entry = {{"source", RelativeTo(v->image, root)},
                    {"source_sha256", Sha256Hex(source)},
                    {"camera", CameraKey(v->camera)}};
      const fs::path out = root / d.image;
      const auto it = manifest.find(v->frame->name);
      bool reuse = false;
      if (it != manifest.end() && it->is_object() && IsFile(out)) {
        Json old = *it;
        const std::string out_sha = old.value("sha256", "");
        old.erase("sha256");
        old.erase("mask_sha256");
        reuse = old == entry && Sha256Hex(ReadFile(out)) == out_sha;
        if (reuse && !d.mask.empty())
          reuse = IsFile(root / d.mask) &&
                  Sha256Hex(ReadFile(root / d.mask)) == it->value("mask_sha256", "");
      }
      if (reuse) {
        images[v->frame->name] = *it;
        continue;
      }
      const cv::Mat img = cv::imdecode(
          cv::Mat(1, static_cast<int>(source.size()), CV_8U, const_cast<char*>(source.data())),
          cv::IMREAD_UNCHANGED);
      if (img.empty())
        throw FormatError(file, v->frame->where,
                          "image " + Printable(v->image.string()) + " is not a readable image");
      std::vector<uchar> png;
      cv::imencode(".png", undistort(img, v->camera, cv::INTER_LINEAR), png);
      const std::string bytes(png.begin(), png.end());
      WriteFileAtomic(out, bytes);
      entry["sha256"] = Sha256Hex(bytes);
      if (!d.mask.empty()) {
        std::vector<uchar> mpng;
        cv::imencode(
            ".png",
            v->undistorted_mask.empty()
                ? undistort(ReadImage(v->mask, cv::IMREAD_GRAYSCALE, file, v->frame->where, "mask"),
                            v->camera, cv::INTER_NEAREST)
                : v->undistorted_mask,
            mpng);
        const std::string mbytes(mpng.begin(), mpng.end());
        WriteFileAtomic(root / d.mask, mbytes);
        entry["mask_sha256"] = Sha256Hex(mbytes);
      }
      images[v->frame->name] = entry;
    }
    // Entries of frames this run did not use are kept: another region may use them again.
    for (auto it = manifest.begin(); it != manifest.end(); ++it)
      if (!images.contains(it.key())) images[it.key()] = it.value();
    const Json doc = {{"format", kManifestFormat},
                      {"version", kManifestVersion},
                      {"what",
                       "images undistorted by grop make-pairs --protocol capture "
                       "(docs/captures.md): OpenCV initUndistortRectifyMap + remap onto "
                       "the same K and size"},
                      {"images", images}};
    WriteFileAtomic(manifest_path, doc.dump(1) + "\n");
  }
  return list;
}

}  // namespace grop::pairs
