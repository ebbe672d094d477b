#include "pairs/synth.h"

#include <cstdio>
#include <thread>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/json_fields.h"
#include "renderers/view_folders.h"

namespace grop::pairs {

namespace fs = std::filesystem;

fs::path EnsureSynthRenders(const SynthOptions& o) {
  if (o.split != "test" && o.split != "train")
    throw UsageError("--split must be test or train, got " + Quoted(o.split));
  if (o.objects < 1 || o.views < 1 || o.size < 16)
    throw UsageError("synth: objects, views must be >= 1 and size >= 16");
  const fs::path dir = o.cache / o.split;
  render::RenderJob job;
  job.objects = render::ProceduralObjects(render::SplitFromName(o.split), o.objects);
  job.out_dir = dir;
  job.views = o.views;
  job.size = o.size;
  job.seed = o.seed;
  job.threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  const Json stamp = {{"format", "grop-synth-renders"},
                      {"version", 1},
                      {"split", o.split},
                      {"objects", o.objects},
                      {"views", o.views},
                      {"size", o.size},
                      {"seed", o.seed},
                      {"msaa", job.renderer.msaa_samples},
                      // Renders of the other anti-aliasing differ along silhouettes: not reused.
                      {"antialiasing", render::AntiAliasingName(job.renderer.antialiasing)}};
  const fs::path stamp_file = dir / "render.json";
  std::error_code ec;
  if (fs::exists(stamp_file, ec)) {
    try {
      if (Json::parse(ReadFile(stamp_file)) == stamp) return dir;
    } catch (const std::exception&) {
    }
    if (!o.quiet)
      std::fprintf(stderr, "%s: parameters changed, rendering again\n", stamp_file.c_str());
  }
  fs::remove(stamp_file, ec);
  if (!o.quiet) {
    job.progress = [last = -1](const render::RenderProgress& p) mutable {
      if (p.objects_total == 0) return;
      const int pct = static_cast<int>(100 * p.objects_done / p.objects_total);
      if (pct / 10 != last / 10 || p.objects_done == p.objects_total) {
        std::fprintf(stderr, "rendering GROP-Synth: %d/%d objects, %lld views\n", p.objects_done,
                     p.objects_total, static_cast<long long>(p.views_done));
        last = pct;
      }
    };
  }
  render::RenderViewFolders(job);
  WriteFileAtomic(stamp_file, stamp.dump(2) + "\n");
  return dir;
}

}  // namespace grop::pairs
