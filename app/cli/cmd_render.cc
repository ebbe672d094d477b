// grop render --meshes DIR | --procedural N [--split train|test] --out DIR [--views 12]
//             [--size 256] [--threads N] [--poses POSES.json] [--background SPEC] ...
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>

#include "app/cli/commands.h"
#include "grop/error.h"
#include "grop/files.h"
#include "grop/json_fields.h"
#include "renderers/view_folders.h"

namespace grop::cli {

namespace {

namespace fs = std::filesystem;
using render::GivenView;

struct RenderArgs {
  std::string meshes, out, split = "test", poses, background = "transparent", save_mesh;
  int64_t procedural = 0;
  int views = 12, size = 256, threads = 1, msaa = 4;
  std::string antialias = "supersample";
  uint64_t seed = 0;
  double depth_scale = 0;
  bool normalize = false, no_normalize = false, quiet = false, keep_going = false;
};

std::vector<GivenView> ReadViews(const JsonIn& in, const Json& obj, const std::string& path) {
  std::vector<GivenView> out;
  const Json& views = in.Array(in.Get(obj, "views", path), JsonIn::Join(path, "views"));
  const Json* w0 = in.Find(obj, "width", path);
  const Json* h0 = in.Find(obj, "height", path);
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string at = JsonIn::Join(path, "views") + "[" + std::to_string(i) + "]";
    const Json& v = in.Object(views[i], at);
    GivenView g;
    g.K = in.Mat3At(in.Get(v, "K", at), at + ".K");
    g.R = in.Mat3At(in.Get(v, "R", at), at + ".R");
    const auto t = in.Numbers(in.Get(v, "t", at), 3, at + ".t");
    g.t = Vec3(t[0], t[1], t[2]);
    const Json* w = in.Find(v, "width", at);
    const Json* h = in.Find(v, "height", at);
    if (!w) w = w0;
    if (!h) h = h0;
    if (!w || !h) in.Fail(at, "needs width and height (per view or at the top)");
    g.width = static_cast<int>(in.Integer(*w, at + ".width"));
    g.height = static_cast<int>(in.Integer(*h, at + ".height"));
    std::string why;
    if (!IsRotation(g.R, 1e-4, &why)) in.Fail(at + ".R", why);
    if (const Json* l = in.Find(v, "light", at)) {
      const Json& pos = l->is_object() ? in.Get(*l, "position", at + ".light") : *l;
      const auto p = in.Numbers(pos, 3, at + ".light.position");
      g.light = Vec3(p[0], p[1], p[2]);
    }
    out.push_back(g);
  }
  if (out.empty()) in.Fail(JsonIn::Join(path, "views"), "no views");
  return out;
}

// POSES.json: {"views": [...]} for every mesh, or {"objects": {NAME: {"views": [...]}}}; each view
// {K, R, t, width, height[, light]} (width/height may sit beside "views"). views.json qualifies.
void AttachPoses(const std::string& file, std::vector<render::ObjectSpec>* objects) {
  JsonIn in(file);
  const Json doc = in.Parse(ReadFile(file));
  in.Object(doc, "");
  if (const Json* per = in.Find(doc, "objects", "")) {
    in.Object(*per, "objects");
    for (auto& o : *objects) {
      const Json* entry = in.Find(*per, o.name, "objects");
      if (!entry) in.Fail("objects", "no poses for object '" + o.name + "'");
      o.poses = ReadViews(in, in.Object(*entry, "objects." + o.name), "objects." + o.name);
    }
    return;
  }
  const auto views = ReadViews(in, doc, "");
  for (auto& o : *objects) o.poses = views;
}

class ProgressBar {
 public:
  explicit ProgressBar(bool quiet) : quiet_(quiet), tty_(isatty(2)) {}
  void Update(const render::RenderProgress& p) {
    if (quiet_ || p.views_total == 0) return;
    const auto now = std::chrono::steady_clock::now();
    const bool end = p.objects_done == p.objects_total;
    const int decile = static_cast<int>(10 * p.views_done / p.views_total);
    if (tty_) {
      if (!end && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
      const int width = 30, fill = static_cast<int>(width * p.views_done / p.views_total);
      std::fprintf(stderr, "\rrender [%s%s] %d/%d objects, %lld/%lld views%s",
                   std::string(fill, '#').c_str(), std::string(width - fill, '.').c_str(),
                   p.objects_done, p.objects_total, static_cast<long long>(p.views_done),
                   static_cast<long long>(p.views_total), end ? "\n" : "");
    } else if (decile > last_decile_ || (end && !ended_)) {
      last_decile_ = decile;
      std::fprintf(stderr, "render: %d/%d objects, %lld/%lld views\n", p.objects_done,
                   p.objects_total, static_cast<long long>(p.views_done),
                   static_cast<long long>(p.views_total));
    }
    if (end) ended_ = true;
  }

 private:
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point last_{};
  int last_decile_ = 0;
  bool ended_ = false;
};

int RunRender(const RenderArgs& a) {
  if (a.meshes.empty() == (a.procedural == 0))
    throw UsageError("render: give exactly one of --meshes DIR and --procedural N");
  if (a.procedural < 0) throw UsageError("render: --procedural must be > 0");
  if (!a.poses.empty() && a.meshes.empty())
    throw UsageError("render: --poses needs --meshes (procedural objects use the protocol)");
  if (a.normalize && a.no_normalize)
    throw UsageError("render: --normalize and --no-normalize exclude each other");
  render::RenderJob job;
  if (a.procedural > 0) {
    job.objects = render::ProceduralObjects(render::SplitFromName(a.split), a.procedural);
  } else {
    job.objects = render::MeshObjects(a.meshes);
    if (!a.poses.empty()) {
      if (!fs::is_regular_file(a.poses)) throw UsageError(a.poses + ": no such file");
      AttachPoses(a.poses, &job.objects);
      job.poses_source = a.poses;
    }
  }
  // Given poses are in the mesh's own units unless --normalize; the protocol normalises.
  job.normalize = a.poses.empty() ? !a.no_normalize : a.normalize;
  job.out_dir = a.out;
  job.views = a.views;
  job.size = a.size;
  job.seed = a.seed;
  job.threads = a.threads;
  job.depth_scale = a.depth_scale;
  job.save_mesh = a.save_mesh;
  job.stop_on_error = !a.keep_going;
  job.background = render::BackgroundOptions::Parse(a.background);
  job.renderer.msaa_samples = a.msaa;
  job.renderer.antialiasing = a.antialias == "multisample" ? render::AntiAliasing::kMultisample
                                                           : render::AntiAliasing::kSupersample;
  ProgressBar bar(a.quiet);
  job.progress = [&](const render::RenderProgress& p) { bar.Update(p); };
  const render::RenderSummary s = render::RenderViewFolders(job);
  for (const auto& f : s.failures) std::cerr << "grop: error: " << f << "\n";
  if (!a.quiet)
    std::cout << "rendered " << s.objects << " objects, " << s.views << " views into " << a.out
              << (s.failures.empty() ? "" : " (" + std::to_string(s.failures.size()) + " failed)")
              << "\n";
  return s.failures.empty() ? 0 : 1;
}

}  // namespace

Command AddRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand(
      "render",
      "Render objects into view folders (RGBA, 16-bit depth, mask, views.json) with the OSMesa "
      "renderer: Zero123's camera protocol, or given poses");
  sub->add_option("--meshes", args->meshes,
                  "Folder searched recursively for OBJ, PLY, GLB/glTF, DAE; one object per file");
  sub->add_option("--procedural", args->procedural, "Render N built-in procedural objects");
  sub->add_option("--split", args->split, "Procedural family: train or test")
      ->check(CLI::IsMember({"train", "test"}))
      ->capture_default_str();
  sub->add_option("--out", args->out, "Output folder (one subfolder per object)")->required();
  sub->add_option("--views", args->views, "Views per object (camera protocol)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--size", args->size, "Image side, pixels (camera protocol)")
      ->check(CLI::Range(8, 8192))
      ->capture_default_str();
  sub->add_option("--threads", args->threads, "Render threads; outputs do not depend on it")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  sub->add_option("--seed", args->seed, "Seed of the camera and light draws")
      ->capture_default_str();
  sub->add_option("--poses", args->poses,
                  "JSON with given views {K, R, t, width, height[, light]} (a views.json works): "
                  "'views' for every mesh, or 'objects': {NAME: {'views': [...]}}");
  sub->add_option("--background", args->background,
                  "transparent, color:R,G,B, noise, or images:FOLDER (seeded draw per view)")
      ->capture_default_str();
  sub->add_option("--msaa", args->msaa, "Colour samples per pixel (depth and mask stay exact)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  sub->add_option("--antialias", args->antialias,
                  "How the colour samples are taken: supersample (f x f sub-pixels, f^2 >= msaa; "
                  "faster for dense meshes) or multisample (OpenGL MSAA; faster for objects of "
                  "few triangles filling the image)")
      ->check(CLI::IsMember({"supersample", "multisample"}))
      ->capture_default_str();
  sub->add_option("--depth-scale", args->depth_scale,
                  "Object units per depth PNG step; 0 = smallest power of ten >= 1e-4 that fits")
      ->capture_default_str();
  sub->add_option("--save-mesh", args->save_mesh, "Also write each rendered mesh: glb or obj")
      ->check(CLI::IsMember({"glb", "obj"}));
  sub->add_flag("--normalize", args->normalize,
                "Normalise meshes (largest side 1, centred); the default without --poses");
  sub->add_flag("--no-normalize", args->no_normalize, "Keep the meshes' own units");
  sub->add_flag("--keep-going", args->keep_going, "Render the other objects when one fails");
  sub->add_flag("--quiet", args->quiet, "No progress bar and no summary line");
  return {sub, [args] { return RunRender(*args); }};
}

}  // namespace grop::cli
