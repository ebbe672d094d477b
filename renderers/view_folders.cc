#include "renderers/view_folders.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <thread>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/json_fields.h"
#include "grop/random.h"
#include "renderers/mesh_io.h"

namespace grop::render {

namespace fs = std::filesystem;

namespace {

std::string ViewStem(int i) {
  char b[16];
  std::snprintf(b, sizeof b, "%03d", i);
  return b;
}

std::string PngBytes(const cv::Mat& m, const std::string& what) {
  cv::Mat out = m;
  if (m.type() == CV_8UC4) cv::cvtColor(m, out, cv::COLOR_RGBA2BGRA);
  std::vector<uint8_t> buf;
  if (!cv::imencode(".png", out, buf)) throw IoError("cannot encode " + what + " as PNG");
  return std::string(buf.begin(), buf.end());
}

OrderedJson Vec(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}
OrderedJson RowMajorJson(const Mat3& m) {
  OrderedJson a = OrderedJson::array();
  for (double x : RowMajor(m)) a.push_back(x);
  return a;
}

// JSON indented by 2 with arrays of numbers on one line ("K": [560.0, 0.0, ...]).
std::string DumpCompact(const OrderedJson& doc) {
  const std::string text = doc.dump(2);
  static const std::regex numbers(R"(\[\s*(-?[0-9][-+0-9.eE]*(,\s*-?[0-9][-+0-9.eE]*)*)\s*\])");
  std::string out;
  auto it = std::sregex_iterator(text.begin(), text.end(), numbers);
  size_t last = 0;
  for (; it != std::sregex_iterator(); ++it) {
    out.append(text, last, it->position() - last);
    std::string inner = (*it)[1].str(), flat;
    bool space = false;
    for (char c : inner) {
      if (c == ' ' || c == '\n') {
        space = true;
        continue;
      }
      if (space && !flat.empty() && flat.back() == ',') flat.push_back(' ');
      space = false;
      flat.push_back(c);
    }
    out += "[" + flat + "]";
    last = it->position() + it->length();
  }
  out.append(text, last, std::string::npos);
  return out + "\n";
}

}  // namespace

void CameraProtocol::Check() const {
  if (!(distance_min > 0 && distance_max >= distance_min))
    throw UsageError("camera: need 0 < distance_min <= distance_max");
  if (!(focal_px_at_512 > 0)) throw UsageError("camera: focal_px_at_512 must be > 0");
  if (!(light_min.array() <= light_max.array()).all())
    throw UsageError("camera: light_min must be <= light_max");
  if (ambient < 0 || diffuse < 0) throw UsageError("camera: ambient and diffuse must be >= 0");
}

void RenderJob::Check() const {
  if (views < 1 || views > 100000) throw UsageError("render: views must be in 1..100000");
  if (size < 8 || size > 8192) throw UsageError("render: size must be in 8..8192");
  if (threads < 1 || threads > 256) throw UsageError("render: threads must be in 1..256");
  if (depth_scale < 0 || !std::isfinite(depth_scale))
    throw UsageError("render: depth_scale must be >= 0");
  if (!save_mesh.empty() && save_mesh != "glb" && save_mesh != "obj")
    throw UsageError("render: save_mesh must be '', 'glb' or 'obj'");
  if (out_dir.empty()) throw UsageError("render: no output folder");
  camera.Check();
  renderer.Check();
  procedural.Check();
  std::map<std::string, int> names;
  for (const auto& o : objects) {
    if (o.name.empty() || o.name.find('/') != std::string::npos || o.name == "." || o.name == "..")
      throw UsageError("render: bad object name '" + o.name + "'");
    if (++names[o.name] > 1) throw UsageError("render: two objects named '" + o.name + "'");
    if (o.mesh.empty() && !o.split)
      throw UsageError("render: object '" + o.name + "' has no source");
  }
}

std::vector<ObjectSpec> ProceduralObjects(Split split, int64_t count) {
  std::vector<ObjectSpec> out;
  for (int64_t i = 0; i < count; ++i) {
    ObjectSpec o;
    o.name = ProceduralName(split, i);
    o.split = split;
    o.index = i;
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<ObjectSpec> MeshObjects(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw UsageError(dir.string() + ": no such folder");
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && IsMeshFile(e.path())) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw UsageError(dir.string() + ": no mesh files (OBJ, PLY, GLB, glTF, DAE)");
  std::map<fs::path, int> per_folder;
  for (const auto& f : files) ++per_folder[f.parent_path()];
  std::vector<ObjectSpec> out;
  std::map<std::string, int> used;
  for (const auto& f : files) {
    ObjectSpec o;
    o.mesh = f;
    const bool alone = per_folder[f.parent_path()] == 1 && f.parent_path() != dir;
    o.name = alone ? f.parent_path().filename().string() : f.stem().string();
    out.push_back(o);
    ++used[o.name];
  }
  for (auto& o : out)
    if (used[o.name] > 1) {  // clash: spell out the relative path
      std::string rel = fs::relative(o.mesh, dir).replace_extension().string();
      std::replace(rel.begin(), rel.end(), '/', '_');
      o.name = rel;
    }
  return out;
}

GivenView ProtocolView(const RenderJob& job, const std::string& object, int view) {
  Rng rng(job.seed, "grop-render/" + object + "/view-" + std::to_string(view));
  const double cz = rng.Uniform(-1, 1), az = rng.Uniform(0, 2 * std::numbers::pi);
  const double sz = std::sqrt(std::max(0.0, 1 - cz * cz));
  const Vec3 dir(sz * std::cos(az), sz * std::sin(az), cz);
  const double dist = rng.Uniform(job.camera.distance_min, job.camera.distance_max);
  Vec3 light;
  for (int i = 0; i < 3; ++i)
    light[i] = rng.Uniform(job.camera.light_min[i], job.camera.light_max[i]);

  const Vec3 f = -dir;
  Vec3 right = f.cross(Vec3(0, 0, 1));
  if (right.norm() < 1e-9) right = f.cross(Vec3(0, 1, 0));
  right.normalize();
  const Vec3 down = f.cross(right);
  GivenView v;
  v.R.row(0) = right;
  v.R.row(1) = down;
  v.R.row(2) = f;
  v.t = -v.R * (dist * dir);
  const double fpx = job.camera.focal_px_at_512 * job.size / 512.0, c = (job.size - 1) / 2.0;
  v.K << fpx, 0, c, 0, fpx, c, 0, 0, 1;
  v.width = v.height = job.size;
  v.light = light;
  return v;
}

int RenderViewFolder(Renderer& renderer, const ObjectSpec& object, const RenderJob& job) {
  Mesh mesh;
  Normalization norm;
  OrderedJson source;
  if (object.split) {
    mesh = MakeProceduralObject(*object.split, object.index, job.procedural);
    source = {{"kind", "procedural"},
              {"split", SplitName(*object.split)},
              {"index", object.index},
              {"seed", ProceduralSeed(*object.split, object.index)},
              {"generator", "grop-procedural-v1"},
              {"texture_size", job.procedural.texture_size}};
  } else {
    MeshLoadOptions load;
    load.normalize = job.normalize;
    LoadedMesh lm = LoadMesh(object.mesh, load);
    mesh = std::move(lm.mesh);
    norm = lm.normalization;
    source = {{"kind", "mesh"}, {"path", object.mesh.string()}};
    if (!lm.warnings.empty()) source["warnings"] = lm.warnings;
  }
  const fs::path dir = job.out_dir / object.name;
  fs::create_directories(dir);
  if (!job.save_mesh.empty()) SaveMesh(mesh, dir / ("mesh." + job.save_mesh));

  const MeshId id = renderer.Add(mesh);
  struct Done {
    GivenView view;
    Light light;
    RenderOutput out;
  };
  std::vector<Done> done;
  const bool given = !object.poses.empty();
  const int n = given ? static_cast<int>(object.poses.size()) : job.views;
  const std::vector<fs::path> bg_images = ListBackgroundImages(job.background);
  try {
    for (int i = 0; i < n; ++i) {
      Done d;
      d.view = given ? object.poses[i] : ProtocolView(job, object.name, i);
      if (d.view.light) {
        d.light.position = *d.view.light;
        d.light.in_camera_frame = false;
      }
      d.light.ambient = job.camera.ambient;
      d.light.diffuse = job.camera.diffuse;
      RenderRequest rq;
      rq.mesh = id;
      rq.K = d.view.K;
      rq.R = d.view.R;
      rq.t = d.view.t;
      rq.width = d.view.width;
      rq.height = d.view.height;
      rq.light = d.light;
      renderer.Render(rq, &d.out);
      if (job.background.kind != BackgroundOptions::Kind::kTransparent) {
        Rng bg_rng(job.seed,
                   "grop-render/" + object.name + "/view-" + std::to_string(i) + "/background");
        d.out.color = ApplyBackground(d.out.color, job.background, bg_images, bg_rng);
      }
      done.push_back(std::move(d));
      if (job.progress) job.progress({});  // a view done (RenderViewFolders counts)
    }
  } catch (...) {
    renderer.Remove(id);
    throw;
  }
  renderer.Remove(id);

  double scale = job.depth_scale;
  if (scale == 0) {
    double max_depth = 0;
    for (const auto& d : done) {
      double lo, hi;
      cv::minMaxLoc(d.out.depth, &lo, &hi);
      max_depth = std::max(max_depth, hi);
    }
    scale = 1e-4;
    while (max_depth / scale > 65535) scale *= 10;
  }
  OrderedJson views = OrderedJson::array();
  for (int i = 0; i < n; ++i) {
    const Done& d = done[i];
    const std::string stem = ViewStem(i);
    cv::Mat depth16;
    d.out.depth.convertTo(depth16, CV_16U, 1.0 / scale);
    WriteFileAtomic(dir / (stem + ".png"), PngBytes(d.out.color, "colour"));
    WriteFileAtomic(dir / (stem + "_depth.png"), PngBytes(depth16, "depth"));
    WriteFileAtomic(dir / (stem + "_mask.png"), PngBytes(d.out.mask, "mask"));
    OrderedJson light = {{"position", Vec(d.light.position)},
                         {"frame", d.light.in_camera_frame ? "camera" : "object"},
                         {"ambient", d.light.ambient},
                         {"diffuse", d.light.diffuse}};
    views.push_back({{"image", stem + ".png"},
                     {"depth", stem + "_depth.png"},
                     {"mask", stem + "_mask.png"},
                     {"width", d.view.width},
                     {"height", d.view.height},
                     {"K", RowMajorJson(d.view.K)},
                     {"R", RowMajorJson(d.view.R)},
                     {"t", Vec(d.view.t)},
                     {"light", light}});
  }
  OrderedJson camera;
  if (given) {
    camera = {{"name", "given-poses"}, {"file", job.poses_source}};
  } else {
    camera = {
        {"name", "zero123"},
        {"seed", job.seed},
        {"views", job.views},
        {"size", job.size},
        {"distance", {job.camera.distance_min, job.camera.distance_max}},
        {"focal_px_at_512", job.camera.focal_px_at_512},
        {"fov_deg", 2 * std::atan(256.0 / job.camera.focal_px_at_512) * 180 / std::numbers::pi},
        {"principal_point", "image centre, (size - 1) / 2"},
        {"up", "object +z up in the image"},
        {"light_box", {{"min", Vec(job.camera.light_min)}, {"max", Vec(job.camera.light_max)}}},
        {"draws",
         "Rng(DeriveSeed(seed, 'grop-render/NAME/view-I')): cos(polar) U(-1,1), "
         "azimuth U(0,2pi), distance, light x, y, z"}};
  }
  const int w = n ? done[0].view.width : 0, h = n ? done[0].view.height : 0;
  OrderedJson doc = {
      {"format", "grop-views"},
      {"version", 1},
      {"object", object.name},
      {"source", source},
      {"normalization",
       {{"scale", norm.scale},
        {"center", Vec(norm.center)},
        {"meaning", "object point = scale * (mesh point - center)"}}},
      {"width", w},
      {"height", h},
      {"conventions",
       "x_cam = R x_obj + t, OpenCV camera axes (x right, y down, z forward); K with pixel "
       "centres at integer coordinates; image row 0 at the top; R, t, depth in object units"},
      {"depth",
       {{"format", "png16"},
        {"depth_scale", scale},
        {"meaning", "camera z = value * depth_scale"},
        {"empty", 0}}},
      {"mask", {{"format", "png8"}, {"meaning", "255 where the pixel centre sees the object"}}},
      {"camera", camera},
      {"renderer",
       {{"backend", "osmesa"},
        {"description", renderer.Description()},
        {"msaa_samples", job.renderer.msaa_samples},
        {"antialiasing", AntiAliasingName(job.renderer.antialiasing)},
        {"shading", "base colour * (ambient + diffuse * max(0, n.l)), point light"}}},
      {"background", job.background.ToJson()},
      {"views", views}};
  if (!job.save_mesh.empty()) doc["mesh"] = "mesh." + job.save_mesh;
  WriteFileAtomic(dir / "views.json", DumpCompact(doc));
  return n;
}

RenderSummary RenderViewFolders(const RenderJob& job) {
  job.Check();
  RenderSummary summary;
  const int count = static_cast<int>(job.objects.size());
  std::vector<std::exception_ptr> errors(count);
  std::vector<int> views_of(count, 0);
  std::atomic<int> next{0};
  std::mutex mu;
  RenderProgress progress;
  progress.objects_total = count;
  for (const auto& o : job.objects)
    progress.views_total += o.poses.empty() ? job.views : static_cast<int64_t>(o.poses.size());
  std::atomic<bool> stop{false};

  RenderJob worker_job = job;
  worker_job.progress = [&](const RenderProgress&) {
    std::lock_guard<std::mutex> lock(mu);
    ++progress.views_done;
    if (job.progress) job.progress(progress);
  };
  auto work = [&] {
    std::unique_ptr<Renderer> renderer;
    try {
      renderer = CreateRenderer(Backend::kOsMesa, job.renderer);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      for (int i = next.exchange(count); i < count; ++i) errors[i] = std::current_exception();
      return;
    }
    for (int i = next++; i < count && !stop; i = next++) {
      try {
        views_of[i] = RenderViewFolder(*renderer, job.objects[i], worker_job);
      } catch (...) {
        errors[i] = std::current_exception();
        if (job.stop_on_error) stop = true;
      }
      std::lock_guard<std::mutex> lock(mu);
      ++progress.objects_done;
      if (job.progress) job.progress(progress);
    }
  };
  const int threads = std::min(job.threads, std::max(1, count));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();

  for (int i = 0; i < count; ++i) {
    if (errors[i]) {
      if (job.stop_on_error) std::rethrow_exception(errors[i]);
      try {
        std::rethrow_exception(errors[i]);
      } catch (const std::exception& e) {
        summary.failures.push_back(job.objects[i].name + ": " + e.what());
      }
      continue;
    }
    if (views_of[i]) ++summary.objects;
    summary.views += views_of[i];
  }
  return summary;
}

}  // namespace grop::render
