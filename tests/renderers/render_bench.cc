// Renderer throughput: views per second with colour and depth read back (renderer.h), for the
// LM-O duck (obj_000009.ply, 15,820 faces) and can (obj_000005.ply, 45,666 faces) at 800 mm and a
// procedural object, at 256x256 and 640x480, on 1 and 2 threads (one renderer each). "msaa:N" is
// RendererOptions::msaa_samples with the default supersampling; "aa:multisample" is OpenGL
// multisampling instead, "full-frame" renders the whole image (restrict_to_object = false).
//
// Every case runs twice: first "Default/..." with glibc's default allocator settings, then, after
// grop::TuneAllocatorForThroughput(), "Tuned/..." (the settings are process-wide and cannot be
// undone, hence this order). The ratios are printed at the end.
//
//   build/tests/grop_render_bench [--benchmark_filter=REGEX]   (REGEX applies to both phases)
#include <benchmark/benchmark.h>

#include "bench_ratio_reporter.h"

#include <iostream>
#include <map>
#include <mutex>

#include "grop/allocator.h"
#include "renderers/mesh_io.h"
#include "renderers/procedural.h"
#include "renderers/renderer.h"
#include "test_util.h"

namespace grop::render {
namespace {

const Mesh& MeshFor(const std::string& name) {
  static std::mutex mu;
  static std::map<std::string, Mesh> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  Mesh m;
  if (name == "procedural") {
    m = MakeProceduralObject(Split::kTest, 0);
  } else {
    const auto data = grop::testing::SharedDataDir();
    const auto file = name == "duck" ? "obj_000009.ply" : "obj_000005.ply";
    m = LoadMesh(data / "lmo-mini" / "models" / file).mesh;
  }
  return cache.emplace(name, std::move(m)).first->second;
}

// `outputs`: "" colour and depth (the benchmark's figure); "color" or "depth" alone, which split
// the anti-aliased case into its two passes (osmesa_renderer.h: depth and mask come from a
// single-sample pass, colour from a supersampled or multisampled one; with msaa 1 one pass gives
// both).
void BM_Render(benchmark::State& state, std::string mesh, int width, int height,
               RendererOptions options, std::string outputs) {
  if (mesh != "procedural" && grop::testing::SharedDataDir().empty()) {
    state.SkipWithError("../shared/data absent");
    for (auto _ : state) {
    }
    return;
  }
  auto r = CreateRenderer(Backend::kOsMesa, options);
  RenderRequest rq;
  rq.mesh = r->Add(MeshFor(mesh));
  rq.width = width;
  rq.height = height;
  const double s = width / 640.0;
  if (mesh == "procedural") {
    const double f = 560.0 * width / 512;
    rq.K << f, 0, (width - 1) / 2.0, 0, f, (height - 1) / 2.0, 0, 0, 1;
    rq.t = Vec3(0, 0, 2.0);
  } else {
    rq.K << 572.4114 * s, 0, (width - 1) / 2.0, 0, 573.57043 * s, (height - 1) / 2.0, 0, 0, 1;
    rq.t = Vec3(0, 0, 800);
  }
  rq.want_mask = false;
  rq.want_color = outputs != "depth";
  rq.want_depth = outputs != "color";
  RenderOutput out;
  int i = 0;
  for (auto _ : state) {
    rq.R = RotZ(0.3 * i) * RotX(2.0 + 0.2 * (i % 16));
    r->Render(rq, &out);
    benchmark::DoNotOptimize(rq.want_color ? out.color.data : out.depth.data);
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["views/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void Register(const std::string& phase) {
  struct Case {
    const char* mesh;
    int w, h, msaa;
    const char* outputs = "";
    AntiAliasing aa = AntiAliasing::kSupersample;
    bool full_frame = false;
  };
  const AntiAliasing gl = AntiAliasing::kMultisample;
  const Case cases[] = {{"duck", 256, 256, 4},
                        {"duck", 256, 256, 4, "", gl},
                        {"duck", 640, 480, 4},
                        {"duck", 640, 480, 4, "", gl},
                        {"duck", 640, 480, 4, "", gl, true},
                        {"duck", 640, 480, 4, "color"},
                        {"duck", 640, 480, 4, "depth"},
                        {"duck", 640, 480, 9},
                        {"duck", 640, 480, 1},
                        {"duck", 640, 480, 1, "", {}, true},
                        {"duck", 640, 480, 1, "color"},
                        {"can", 256, 256, 4},
                        {"can", 640, 480, 4},
                        {"can", 640, 480, 4, "", gl},
                        {"procedural", 256, 256, 4},
                        {"procedural", 256, 256, 4, "", gl},
                        {"procedural", 640, 480, 4},
                        {"procedural", 640, 480, 4, "", gl}};
  for (const Case& c : cases) {
    std::string name = phase + "/" + c.mesh + "/" + std::to_string(c.w) + "x" +
                       std::to_string(c.h) + "/msaa:" + std::to_string(c.msaa);
    if (c.aa == gl) name += "/aa:multisample";
    if (c.full_frame) name += "/full-frame";
    if (*c.outputs) name += std::string("/only:") + c.outputs;
    const RendererOptions options{.msaa_samples = c.msaa,
                                  .max_size = 8192,
                                  .antialiasing = c.aa,
                                  .restrict_to_object = !c.full_frame};
    benchmark::RegisterBenchmark(name.c_str(), BM_Render, c.mesh, c.w, c.h, options,
                                 std::string(c.outputs))
        ->Threads(1)
        ->Threads(2)
        ->UseRealTime()
        ->MinTime(0.5)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace
}  // namespace grop::render

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  grop::testing::RatioReporter reporter;
  grop::render::Register("Default");
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::ClearRegisteredBenchmarks();
  grop::TuneAllocatorForThroughput();
  grop::render::Register("Tuned");
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintRatios("per view");
  benchmark::Shutdown();
  return 0;
}
