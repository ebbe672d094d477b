// Rendering objects into view folders: the library behind `grop render`, also called by
// `grop make-pairs` for the built-in synthetic benchmark.
//
// One folder per object, OUT/NAME/, holding per view i (three digits, as Zero123's renders):
//   NNN.png        RGBA 8-bit (straight alpha; alpha 255 everywhere when a background is set)
//   NNN_depth.png  16-bit grey: camera z = value * depth_scale in object units, 0 = empty
//   NNN_mask.png   8-bit grey: 255 where the object covers the pixel centre, else 0
// and views.json (format "grop-views", version 1) with every parameter used:
//   object, source ({kind: "mesh", path} or {kind: "procedural", split, index, seed}),
//   normalization {scale, center[3]}: mesh point p is the object point scale * (p - center),
//   width, height, depth {format: "png16", depth_scale, empty: 0}, camera (the protocol and
//   its parameters, or the poses file), renderer (backend, description, msaa, shading), background,
//   views: [{image, depth, mask, K (9, row-major, pixel centres at integer coordinates), R (9,
//   row-major, object-to-camera, OpenCV axes), t (3, object units), light {position[3], frame,
//   ambient, diffuse}}].
// So x_cam = R * scale * (p - center) + t, and (u, v) = K x_cam / z_cam: a render can be checked
// from views.json alone. File names in views.json are relative to the object's folder.
//
// Default camera protocol: Zero123's (PROTOCOL.md): the object normalised (largest bounding-box
// side 1, centred); per view a direction uniform on the sphere, distance U(1.5, 2.2), looking at
// the origin with the object's +z up in the image (the camera's -y); fx = fy = 560 px * size / 512
// (field of view 2 atan(256 / 560) = 49.13 deg), principal point at the image centre
// ((size - 1) / 2); one point light at x, y ~ U(-1, 1), z ~ U(0.5, 1.5) in the object frame.
// The draws of view i of object NAME come from grop::Rng(DeriveSeed(seed,
// "grop-render/NAME/view-i")), in the order: cos(polar) ~ U(-1, 1), azimuth ~ U(0, 2 pi), distance,
// light x, y, z; the background from the key ".../background". Outputs are therefore byte-identical
// whatever the thread count or object order.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grop/rotation.h"
#include "renderers/background.h"
#include "renderers/procedural.h"
#include "renderers/renderer.h"

namespace grop::render {

// Zero123's camera and light distribution (PROTOCOL.md, "Objaverse pairs").
struct CameraProtocol {
  double distance_min = 1.5, distance_max = 2.2;                    // object units
  double focal_px_at_512 = 560.0;                                   // fx = fy = this * size / 512
  Vec3 light_min = Vec3(-1, -1, 0.5), light_max = Vec3(1, 1, 1.5);  // object frame
  double ambient = 0.35, diffuse = 0.75;                            // Light (renderer.h)
  void Check() const;                                               // throws UsageError
};

// A given view (`grop render --poses`): K, R, t in the object frame as rendered (the mesh's own
// units unless normalised), image size, and optionally the light (object frame; default: at the
// camera).
struct GivenView {
  Mat3 K = Mat3::Identity();
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  int width = 0, height = 0;
  std::optional<Vec3> light;
};

struct ObjectSpec {
  std::string name;            // the folder name under RenderJob::out_dir
  std::filesystem::path mesh;  // a mesh file (mesh_io.h); empty for a procedural object
  std::optional<Split> split;  // procedural: family and index (procedural.h)
  int64_t index = 0;
  std::vector<GivenView> poses;  // non-empty: render these instead of the camera protocol
};

struct RenderProgress {
  int objects_done = 0, objects_total = 0;
  int64_t views_done = 0, views_total = 0;
};

struct RenderJob {
  std::vector<ObjectSpec> objects;
  std::filesystem::path out_dir;
  int views = 12;             // per object, for the camera protocol
  int size = 256;             // square image side, pixels, for the camera protocol
  uint64_t seed = 0;          // the run's seed (DeriveSeed above)
  int threads = 1;            // renderer threads (one context each); outputs do not depend on it
  bool normalize = true;      // normalise mesh files (procedural objects are born normalised)
  double depth_scale = 0;     // object units per depth PNG step; 0: per object, the smallest
                              // 10^k (k >= -4) that holds the largest depth
  std::string save_mesh;      // "", "glb" or "obj": also write the rendered (normalised) mesh as
                              // NAME/mesh.glb or NAME/mesh.obj (+ .mtl, PNGs)
  bool stop_on_error = true;  // false: record failed objects in the summary and go on
  CameraProtocol camera;
  BackgroundOptions background;
  RendererOptions renderer;
  ProceduralOptions procedural;
  std::string poses_source;  // recorded in views.json when objects carry poses
  // Called from worker threads, one call at a time: by RenderViewFolders with the running counts
  // after every view and every object; by RenderViewFolder alone with all-zero counts after every
  // view.
  std::function<void(const RenderProgress&)> progress;

  void Check() const;  // throws UsageError
};

struct RenderSummary {
  int objects = 0;
  int64_t views = 0;
  std::vector<std::string> failures;  // "NAME: message", in object order
};

// The procedural objects index 0..count-1 of a split, named ProceduralName (procedural.h).
std::vector<ObjectSpec> ProceduralObjects(Split split, int64_t count);
// Every mesh file under dir (recursively, sorted; OBJ, PLY, GLB/glTF, DAE): one object each, named
// after its folder when that folder holds only this mesh file, else after the file's stem (with
// the relative folder path, '/' replaced by '_', when names would clash). Throws UsageError when
// there is none.
std::vector<ObjectSpec> MeshObjects(const std::filesystem::path& dir);

// The Zero123 view i of an object (see above): K, R, t, light. Exposed for tests and tools.
GivenView ProtocolView(const RenderJob& job, const std::string& object, int view);

// Renders one object with the caller's renderer (on the caller's thread) into out_dir/NAME and
// returns the number of views. Throws (grop::FormatError, IoError, std::invalid_argument) with
// a message naming the object's file.
int RenderViewFolder(Renderer& renderer, const ObjectSpec& object, const RenderJob& job);

// Renders every object of the job on job.threads threads. With stop_on_error, the first failure
// (in object order among those that failed) is rethrown after the threads finished.
RenderSummary RenderViewFolders(const RenderJob& job);

}  // namespace grop::render
