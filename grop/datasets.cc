#include "grop/datasets.h"

#include <algorithm>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/npy.h"

namespace grop {

namespace fs = std::filesystem;

namespace {

const char* const kLinemodNames[] = {
    "",        "ape",  "benchvise", "bowl", "camera",      "can",  "cat",  "cup",
    "driller", "duck", "eggbox",    "glue", "holepuncher", "iron", "lamp", "phone"};

std::string Pad6(int v) {
  char b[16];
  std::snprintf(b, sizeof b, "%06d", v);
  return b;
}

Json ReadJsonFile(const fs::path& p) {
  JsonIn in(p.string());
  return in.Parse(ReadFile(p));
}

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::vector<fs::path> SortedSubdirs(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Image size from the file header (decodes only when the codec needs to).
cv::Size ImageSize(const fs::path& p) {
  cv::Mat m = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) throw IoError(p.string() + ": missing or not a readable image");
  return m.size();
}

}  // namespace

std::string LinemodObjectName(int id) {
  if (id >= 1 && id <= 15) return kLinemodNames[id];
  return "obj_" + Pad6(id);
}

int LinemodObjectId(const std::string& name) {
  for (int i = 1; i <= 15; ++i)
    if (name == kLinemodNames[i]) return i;
  if (name.rfind("obj_", 0) == 0) {
    try {
      return std::stoi(name.substr(4));
    } catch (...) {
    }
  }
  return -1;
}

std::string DetectDatasetKind(const fs::path& root) {
  if (!IsDir(root)) throw IoError(root.string() + ": no such folder");
  if (IsFile(root / "camera.json") || IsDir(root / "test")) {
    if (!IsFile(root / "camera.json"))
      throw FormatError(root.string(), "camera.json", "missing: not a BOP dataset");
    return "bop";
  }
  const fs::path base = IsDir(root / "views_release") ? root / "views_release" : root;
  for (const auto& d : SortedSubdirs(base)) {
    if (IsFile(d / "views.json")) return "grop-render";
    if (IsFile(d / "000.npy") || IsFile(d / "000.png")) return "zero123";
  }
  throw FormatError(root.string(), "",
                    "not a dataset GROP knows: no camera.json (BOP), no object folders with "
                    "views.json (grop render) or NNN.png + NNN.npy (Zero123)");
}

namespace {

// An integer field that must fit in [lo, hi] (an int: the loaders keep sizes and ids as int).
int IntIn(const JsonIn& in, const Json& v, const std::string& path, int64_t lo, int64_t hi) {
  const int64_t i = in.Integer(v, path);
  if (i < lo || i > hi)
    in.Fail(path, std::to_string(i) + " is out of range [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]");
  return static_cast<int>(i);
}

// A BOP id written as an object key ("6", "000047"): digits only, at most 9 of them.
int KeyId(const JsonIn& in, const std::string& key, const std::string& path) {
  if (key.empty() || key.size() > 9 || key.find_first_not_of("0123456789") != std::string::npos)
    in.Fail(path, "key " + Quoted(key.substr(0, 40)) + " is not an id (digits)");
  return std::stoi(key);
}

constexpr int64_t kMaxInt = std::numeric_limits<int>::max();

}  // namespace

BopCamera ParseBopCamera(std::string_view text, const std::string& file) {
  JsonIn in(file);
  const Json cam = in.Parse(text);
  BopCamera c;
  c.width = IntIn(in, in.Get(cam, "width", ""), "width", 1, kMaxInt);
  c.height = IntIn(in, in.Get(cam, "height", ""), "height", 1, kMaxInt);
  return c;
}

std::vector<int> ParseBopModelsInfo(std::string_view text, const std::string& file) {
  JsonIn in(file);
  const Json info = in.Parse(text);
  in.Object(info, "");
  std::vector<int> ids;
  for (auto it = info.begin(); it != info.end(); ++it) ids.push_back(KeyId(in, it.key(), it.key()));
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::vector<BopImage> ParseBopScene(const BopSceneText& s) {
  JsonIn gin(s.gt_file), iin(s.gt_info_file), kin(s.camera_file);
  const Json gt = gin.Parse(s.gt), ginfo = iin.Parse(s.gt_info), scam = kin.Parse(s.camera);
  gin.Object(gt, "");
  std::vector<std::pair<int, std::string>> ims;
  for (auto it = gt.begin(); it != gt.end(); ++it)
    ims.emplace_back(KeyId(gin, it.key(), it.key()), it.key());
  std::sort(ims.begin(), ims.end());
  for (size_t i = 1; i < ims.size(); ++i)
    if (ims[i].first == ims[i - 1].first)
      gin.Fail(ims[i].second, "image " + std::to_string(ims[i].first) + " is listed twice (\"" +
                                  ims[i - 1].second + "\" and " + Quoted(ims[i].second) + ")");
  std::vector<BopImage> out;
  for (const auto& [im, key] : ims) {
    BopImage image;
    image.id = im;
    const Json& kj = kin.Get(scam, key, "");
    image.K = kin.Mat3At(kin.Get(kj, "cam_K", key), key + ".cam_K");
    if (const Json* ds = kin.Find(kj, "depth_scale", key)) {
      image.depth_scale = kin.Number(*ds, key + ".depth_scale");
      if (!(image.depth_scale > 0)) kin.Fail(key + ".depth_scale", "must be > 0 (mm per step)");
    }
    const Json& insts = gin.Array(gin.Get(gt, key, ""), key);
    const Json& infos = iin.Array(iin.Get(ginfo, key, ""), key);
    if (infos.size() != insts.size())
      iin.Fail(key, "has " + std::to_string(infos.size()) + " entries but " + s.gt_file + " has " +
                        std::to_string(insts.size()));
    for (size_t g = 0; g < insts.size(); ++g) {
      const std::string path = key + "[" + std::to_string(g) + "]";
      BopInstance b;
      b.obj_id = IntIn(gin, gin.Get(insts[g], "obj_id", path), path + ".obj_id", 0, kMaxInt);
      b.R = gin.Mat3At(gin.Get(insts[g], "cam_R_m2c", path), path + ".cam_R_m2c");
      // Real BOP annotations are not exactly rotations: LM-O's can (obj 5) has a scale of about
      // 1.0045 in its matrices (determinant 1.0137, |R^T R - I| up to 0.0096). Accept up to
      // 0.05 and use the nearest rotation; anything further off is not a rotation.
      std::string why;
      if (!IsRotation(b.R, 5e-2, &why)) gin.Fail(path + ".cam_R_m2c", "not a rotation: " + why);
      b.R = NearestRotation(b.R);
      const auto t = gin.Numbers(gin.Get(insts[g], "cam_t_m2c", path), 3, path + ".cam_t_m2c");
      b.t = Vec3(t[0], t[1], t[2]);
      const auto bb = iin.Numbers(iin.Get(infos[g], "bbox_visib", path), 4, path + ".bbox_visib");
      if (bb[2] > 0 && bb[3] > 0) b.bbox = Box{bb[0], bb[1], bb[2], bb[3]};
      b.visib_fract = iin.Number(iin.Get(infos[g], "visib_fract", path), path + ".visib_fract");
      b.px_count_visib = IntIn(iin, iin.Get(infos[g], "px_count_visib", path),
                               path + ".px_count_visib", -1, kMaxInt);
      image.instances.push_back(b);
    }
    out.push_back(std::move(image));
  }
  return out;
}

Dataset LoadBop(const BopLoadOptions& o) {
  Dataset d;
  d.kind = "bop";
  d.root = o.root;
  const fs::path cam_file = o.root / "camera.json";
  if (!IsFile(cam_file))
    throw FormatError(o.root.string(), "camera.json", "missing: not a BOP dataset");
  const BopCamera camera = ParseBopCamera(ReadFile(cam_file), cam_file.string());

  const fs::path info_file = o.root / "models" / "models_info.json";
  if (IsFile(info_file)) {
    const std::vector<int> known = ParseBopModelsInfo(ReadFile(info_file), info_file.string());
    for (int id : o.object_ids)
      if (!std::binary_search(known.begin(), known.end(), id))
        throw FormatError(info_file.string(), "",
                          "object id " + std::to_string(id) + " is not in the dataset");
  }
  const std::set<int> wanted(o.object_ids.begin(), o.object_ids.end());

  const fs::path split_dir = o.root / o.split;
  if (!IsDir(split_dir))
    throw FormatError(o.root.string(), o.split, "missing split folder " + split_dir.string());
  std::vector<int> scenes = o.scenes;
  if (scenes.empty()) {
    for (const auto& s : SortedSubdirs(split_dir)) {
      try {
        scenes.push_back(std::stoi(s.filename().string()));
      } catch (...) {
      }
    }
  }
  std::map<std::string, std::vector<DatasetView>> by_object;
  std::map<std::string, int> object_ids;
  for (int scene : scenes) {
    const fs::path sd = split_dir / Pad6(scene);
    if (!IsDir(sd)) throw IoError(sd.string() + ": no such scene folder");
    const fs::path gt_file = sd / "scene_gt.json", info_f = sd / "scene_gt_info.json",
                   camf = sd / "scene_camera.json";
    for (const auto& f : {gt_file, info_f, camf})
      if (!IsFile(f)) throw IoError(f.string() + ": missing");
    const std::string gt = ReadFile(gt_file), ginfo = ReadFile(info_f), scam = ReadFile(camf);
    const std::vector<BopImage> images =
        ParseBopScene({gt, ginfo, scam, gt_file.string(), info_f.string(), camf.string()});
    for (const BopImage& image : images) {
      const int im = image.id;
      fs::path rgb = sd / "rgb" / (Pad6(im) + ".png");
      if (!IsFile(rgb) && IsFile(sd / "rgb" / (Pad6(im) + ".jpg")))
        rgb = sd / "rgb" / (Pad6(im) + ".jpg");
      if (!IsFile(rgb))
        throw IoError(rgb.string() + ": missing image (listed in " + gt_file.string() + ")");
      for (size_t g = 0; g < image.instances.size(); ++g) {
        const BopInstance& b = image.instances[g];
        if (!wanted.empty() && !wanted.count(b.obj_id)) continue;
        DatasetView v;
        v.object = LinemodObjectName(b.obj_id);
        object_ids[v.object] = b.obj_id;
        v.key = Pad6(scene) + "-" + Pad6(im) + "-" + std::to_string(g);
        v.image = fs::relative(rgb, o.root).string();
        const fs::path mask =
            sd / "mask_visib" / (Pad6(im) + "_" + Pad6(static_cast<int>(g)) + ".png");
        if (IsFile(mask)) v.mask = fs::relative(mask, o.root).string();
        const fs::path depth = sd / "depth" / (Pad6(im) + ".png");
        if (IsFile(depth)) {
          if (!(image.depth_scale > 0))
            throw FormatError(camf.string(), std::to_string(im) + ".depth_scale",
                              "missing, and " + depth.string() + " needs it");
          v.depth = fs::relative(depth, o.root).string();
          v.depth_scale_mm = image.depth_scale;
        }
        v.K = image.K;
        v.R = b.R;
        v.t = b.t;
        v.width = camera.width;
        v.height = camera.height;
        v.bbox = b.bbox;
        v.visib_fract = b.visib_fract;
        v.px_count_visib = b.px_count_visib;
        by_object[v.object].push_back(std::move(v));
      }
    }
  }
  // Objects in BOP id order.
  std::vector<std::pair<int, std::string>> order;
  for (const auto& [name, id] : object_ids) order.emplace_back(id, name);
  std::sort(order.begin(), order.end());
  for (const auto& [id, name] : order) {
    d.objects.push_back(name);
    for (auto& v : by_object[name]) d.views.push_back(std::move(v));
  }
  d.info = {{"split", o.split}, {"scenes", scenes}};
  return d;
}

Dataset LoadZero123(const fs::path& root) {
  Dataset d;
  d.kind = "zero123";
  d.root = root;
  const fs::path base = IsDir(root / "views_release") ? root / "views_release" : root;
  if (!IsDir(base)) throw IoError(root.string() + ": no such folder");
  // Zero123's camera: 35 mm lens, 32 mm sensor width; principal point at the image centre
  // (centre pixel convention, crop.h: (W - 1) / 2).
  for (const auto& dir : SortedSubdirs(base)) {
    std::vector<fs::path> npys;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".npy") npys.push_back(e.path());
    std::sort(npys.begin(), npys.end());
    if (npys.empty()) continue;
    const std::string object = dir.filename().string();
    d.objects.push_back(object);
    cv::Size size;
    for (const auto& npy : npys) {
      fs::path png = npy;
      png.replace_extension(".png");
      if (!IsFile(png))
        throw IoError(png.string() + ": missing (its pose " + npy.string() + " exists)");
      if (size.width == 0) size = ImageSize(png);
      const NpyArray a = ReadNpy(npy);
      if (a.shape != std::vector<size_t>{3, 4})
        throw FormatError(npy.string(), "shape", "expected a 3x4 world-to-camera matrix");
      Mat3 r;
      Vec3 t;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) r(i, j) = a.data[4 * i + j];
        t[i] = a.data[4 * i + 3];
      }
      std::string why;
      if (!IsRotation(r, 1e-3, &why))
        throw FormatError(npy.string(), "R", "not a rotation: " + why);
      const Mat3 m = CameraAxesChange(CameraAxes::kBlender, CameraAxes::kOpenCV);
      DatasetView v;
      v.object = object;
      v.key = npy.stem().string();
      v.image = fs::relative(png, root).string();
      v.R = NearestRotation(m * r);
      v.t = m * t;
      v.width = size.width;
      v.height = size.height;
      const double f = 35.0 / 32.0 * size.width;
      v.K << f, 0, (size.width - 1) / 2.0, 0, f, (size.height - 1) / 2.0, 0, 0, 1;
      d.views.push_back(std::move(v));
    }
  }
  if (d.objects.empty())
    throw FormatError(root.string(), "", "no Zero123 object folders (NNN.png + NNN.npy) found");
  return d;
}

Dataset LoadRenderFolders(const fs::path& root) {
  Dataset d;
  d.kind = "grop-render";
  d.root = root;
  if (!IsDir(root)) throw IoError(root.string() + ": no such folder");
  for (const auto& dir : SortedSubdirs(root)) {
    const fs::path vj = dir / "views.json";
    if (!IsFile(vj)) continue;
    const Json doc = ReadJsonFile(vj);
    JsonIn in(vj.string());
    const std::string object = dir.filename().string();
    d.objects.push_back(object);
    const Json& views = in.Array(in.Get(doc, "views", ""), "views");
    for (size_t i = 0; i < views.size(); ++i) {
      const std::string path = "views[" + std::to_string(i) + "]";
      const Json& vj_i = views[i];
      DatasetView v;
      v.object = object;
      const std::string image = in.String(in.Get(vj_i, "image", path), path + ".image");
      v.image = fs::relative(dir / image, root).string();
      v.key = fs::path(image).stem().string();
      if (const Json* m = in.Find(vj_i, "mask", path))
        v.mask = fs::relative(dir / in.String(*m, path + ".mask"), root).string();
      if (const Json* dp = in.Find(vj_i, "depth", path)) {
        // views.json's depth.depth_scale is in object units per step; GROP reads an object unit
        // as a metre (Zero123's Blender scenes), so millimetres per step are 1000 times it.
        const Json& dd = in.Get(doc, "depth", "");
        const double s = in.Number(in.Get(dd, "depth_scale", "depth"), "depth.depth_scale");
        if (!(s > 0)) in.Fail("depth.depth_scale", "must be > 0");
        v.depth = fs::relative(dir / in.String(*dp, path + ".depth"), root).string();
        v.depth_scale_mm = 1000.0 * s;
      }
      v.K = in.Mat3At(in.Get(vj_i, "K", path), path + ".K");
      v.R = in.Mat3At(in.Get(vj_i, "R", path), path + ".R");
      std::string why;
      if (!IsRotation(v.R, 1e-6, &why)) in.Fail(path + ".R", "not a rotation: " + why);
      const auto t = in.Numbers(in.Get(vj_i, "t", path), 3, path + ".t");
      v.t = Vec3(t[0], t[1], t[2]);
      cv::Size size;
      // Sizes in [1, INT_MAX]: 0 or a negative size was accepted, and 2^32 + 1 read as 1
      // (tests/fuzz/fuzz_views, regression-* in its corpus).
      if (vj_i.contains("width") && vj_i.contains("height")) {
        size = {IntIn(in, vj_i["width"], path + ".width", 1, kMaxInt),
                IntIn(in, vj_i["height"], path + ".height", 1, kMaxInt)};
      } else if (doc.contains("width") && doc.contains("height")) {
        size = {IntIn(in, doc["width"], "width", 1, kMaxInt),
                IntIn(in, doc["height"], "height", 1, kMaxInt)};
      } else if (doc.contains("size") && doc["size"].is_number()) {
        const int s = IntIn(in, doc["size"], "size", 1, kMaxInt);
        size = {s, s};
      } else {
        size = ImageSize(dir / image);
      }
      v.width = size.width;
      v.height = size.height;
      d.views.push_back(std::move(v));
    }
  }
  if (d.objects.empty())
    throw FormatError(root.string(), "", "no object folders with a views.json found");
  return d;
}

}  // namespace grop
