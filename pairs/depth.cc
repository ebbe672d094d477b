#include "pairs/depth.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "grop/error.h"
#include "grop/files.h"
#include "renderers/mesh_io.h"
#include "renderers/osmesa_renderer.h"

namespace grop::pairs {

namespace fs = std::filesystem;

namespace {

// The dataset views of a pair's reference and query, by the keys in its id.
struct PairViews {
  const DatasetView* ref = nullptr;
  const DatasetView* query = nullptr;
};

std::map<std::pair<std::string, std::string>, const DatasetView*> ViewIndex(const Dataset& d) {
  std::map<std::pair<std::string, std::string>, const DatasetView*> index;
  for (const DatasetView& v : d.views) index[{v.object, v.key}] = &v;
  return index;
}

PairViews Find(const std::map<std::pair<std::string, std::string>, const DatasetView*>& index,
               const Pair& p) {
  const size_t b = p.id.rfind(':');
  const size_t a = b == std::string::npos || b == 0 ? std::string::npos : p.id.rfind(':', b - 1);
  if (a == std::string::npos)
    throw UsageError("pair " + Quoted(p.id) + ": not an OBJECT:REFKEY:QUERYKEY id");
  const std::string rk = p.id.substr(a + 1, b - a - 1), qk = p.id.substr(b + 1);
  PairViews out;
  auto r = index.find({p.object, rk}), q = index.find({p.object, qk});
  if (r == index.end() || q == index.end())
    throw UsageError("pair " + Quoted(p.id) + ": view " + p.object + ":" +
                     (r == index.end() ? rk : qk) + " is not in the dataset");
  out.ref = r->second;
  out.query = q->second;
  return out;
}

}  // namespace

void AttachDatasetDepth(PairList& list, const Dataset& dataset) {
  const auto index = ViewIndex(dataset);
  for (Pair& p : list.pairs) {
    const PairViews v = Find(index, p);
    for (auto [pv, dv] : {std::pair{&p.reference, v.ref}, std::pair{&p.query, v.query}}) {
      if (dv->depth.empty())
        throw UsageError("--depth dataset: view " + dv->object + ":" + dv->key + " (" + dv->image +
                         ") has no depth image in " + dataset.root.string() +
                         (dataset.kind == "bop"
                              ? " (no depth/ folder: use --depth model to render the models)"
                              : ""));
      pv->depth = dv->depth;
      pv->depth_scale = dv->depth_scale_mm;
    }
  }
  list.protocol["depth"] = {
      {"source", dataset.kind == "bop" ? "sensor" : "renderer"},
      {"convention", "16-bit PNG, camera z in mm = value * depth_scale, 0 = none"}};
  if (dataset.kind != "bop") list.protocol["depth"]["unit"] = "object unit read as 1 m";
}

void AttachModelDepth(PairList& list, const Dataset& dataset, const ModelDepthOptions& o) {
  if (dataset.kind != "bop")
    throw UsageError("--depth model: needs a BOP dataset (models/obj_OBJID.ply), not " +
                     dataset.kind);
  if (!(o.depth_scale_mm > 0)) throw UsageError("--depth model: depth_scale must be > 0");
  const auto index = ViewIndex(dataset);
  // The views to render, once each, in list order.
  std::vector<const DatasetView*> todo;
  std::map<const DatasetView*, std::string> file_of;
  for (const Pair& p : list.pairs) {
    const PairViews v = Find(index, p);
    for (const DatasetView* dv : {v.ref, v.query})
      if (!file_of.count(dv)) {
        file_of[dv] = (o.out_dir / dv->object / (dv->key + ".png")).string();
        todo.push_back(dv);
      }
  }
  // One mesh per object, millimetres as BOP ships them.
  std::map<std::string, render::Mesh> meshes;
  for (const DatasetView* dv : todo) {
    if (meshes.count(dv->object)) continue;
    const int id = LinemodObjectId(dv->object);
    char name[32];
    std::snprintf(name, sizeof name, "obj_%06d.ply", id);
    const fs::path model = dataset.root / "models" / name;
    if (!fs::is_regular_file(model))
      throw IoError(model.string() + ": missing (needed by --depth model)");
    meshes[dv->object] = render::LoadMesh(model).mesh;
  }
  fs::create_directories(o.out_dir);
  const int threads = std::clamp<int>(
      o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency()), 1,
      std::max<int>(1, static_cast<int>(todo.size())));
  std::atomic<size_t> next{0};
  std::mutex mu;
  std::string failure;
  auto work = [&] {
    try {
      render::RendererOptions ro;
      ro.msaa_samples = 1;
      auto renderer = render::CreateOsMesaRenderer(ro);
      std::map<std::string, render::MeshId> ids;
      for (size_t k; (k = next.fetch_add(1)) < todo.size();) {
        const DatasetView& v = *todo[k];
        if (!ids.count(v.object)) ids[v.object] = renderer->Add(meshes.at(v.object));
        render::RenderRequest rq;
        rq.mesh = ids[v.object];
        rq.K = v.K;
        rq.width = v.width;
        rq.height = v.height;
        rq.R = v.R;
        rq.t = v.t;
        rq.want_color = false;
        rq.want_mask = false;
        const render::RenderOutput out = renderer->Render(rq);
        cv::Mat depth16;
        out.depth.convertTo(depth16, CV_16U, 1.0 / o.depth_scale_mm);  // mesh units are mm
        std::vector<uint8_t> buf;
        if (!cv::imencode(".png", depth16, buf))
          throw IoError(file_of.at(&v) + ": cannot encode depth");
        fs::create_directories(fs::path(file_of.at(&v)).parent_path());
        WriteFileAtomic(file_of.at(&v), std::string(buf.begin(), buf.end()));
      }
    } catch (const std::exception& e) {
      std::lock_guard lock(mu);
      if (failure.empty()) failure = e.what();
      next = todo.size();
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  if (!failure.empty()) throw std::runtime_error("--depth model: " + failure);
  // The depth paths are relative to dataset.depth_root (the out_dir, absolute here; make-pairs
  // writes it relative to the list's folder, as dataset.root), so the hashed pairs do not depend
  // on where the files are.
  const fs::path depth_root = fs::absolute(o.out_dir).lexically_normal();
  for (Pair& p : list.pairs) {
    const PairViews v = Find(index, p);
    for (auto [pv, dv] : {std::pair{&p.reference, v.ref}, std::pair{&p.query, v.query}}) {
      pv->depth =
          fs::absolute(file_of.at(dv)).lexically_normal().lexically_relative(depth_root).string();
      pv->depth_scale = o.depth_scale_mm;
    }
  }
  list.dataset["depth_root"] = depth_root.string();
  list.protocol["depth"] = {
      {"source", "model"},
      {"how",
       "each object's model (models/obj_OBJID.ply) rendered by OSMesa at the annotated pose "
       "(cam_R_m2c, cam_t_m2c) with cam_K: the model's camera z alone, no occlusion, not a "
       "sensor's"},
      {"convention", "16-bit PNG, camera z in mm = value * depth_scale, 0 = none"},
      {"depth_scale", o.depth_scale_mm}};
}

}  // namespace grop::pairs
