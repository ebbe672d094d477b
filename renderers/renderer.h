// The backend-neutral renderer interface: upload meshes, render them at a camera, read back
// colour, depth and mask.
//
// Conventions (everything at this interface is OpenCV's; the backend hides OpenGL's):
// - Camera axes: x right, y down, z forward. A mesh point p (object frame, mesh units) is at
//   x_cam = R p + t in the camera (R = R_cam_from_obj, t in mesh units), as BOP's cam_R_m2c and
//   cam_t_m2c.
// - Intrinsics K = [fx s cx; 0 fy cy; 0 0 1] in pixels with pixel *centres* at integer coordinates
//   (grop/crop.h): x_cam projects to u = (fx x + s y) / z + cx, v = fy y / z + cy, and pixel
//   (row v, column u) is sampled at its centre. fx != fy (non-square pixels) and s != 0 are fine.
// - Images: row 0 at the top, column 0 at the left, in every output.
// - Clipping: near and far planes come from the mesh's bounding sphere, so nothing of the mesh in
//   front of the camera is clipped by them (parts behind the camera, z <= 0, are not drawn).
//
// Outputs, all pixel-aligned and width x height:
// - color: CV_8UC4 RGBA; RGB is the shaded base colour, alpha the coverage (255 inside, 0 empty,
//   fractional along silhouettes when anti-aliased; RGB is then the mean over the covered samples,
//   straight alpha). Where alpha is 0, RGB is 0.
// - depth: CV_32F, the camera-frame z (not the distance along the ray) of the nearest surface at
// the
//   pixel centre, in the mesh's units; 0 where empty. Not anti-aliased.
// - mask: CV_8U, 255 where depth > 0, else 0 (the pixel centre is covered). Not anti-aliased.
//
// Shading: base colour (mesh.h, Material) times (ambient + diffuse * max(0, n . l)), with n the
// interpolated normal turned towards the camera (two-sided) and l the unit vector from the surface
// point to the light's position. Clamped to 1.
//
// Threads: a Renderer is not thread-safe, and an OSMesa one binds its GL context to the thread that
// created it: create, use and destroy each renderer on one thread. Several renderers on several
// threads render at once.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "grop/rotation.h"
#include "renderers/mesh.h"

namespace grop::render {

// Opaque handle of an uploaded mesh; 0 is never a valid handle.
using MeshId = uint64_t;

struct Light {
  // Light position; in the object frame (mesh units) unless in_camera_frame.
  Vec3 position = Vec3(0, 0, 0);
  bool in_camera_frame = true;  // the default: a light at the camera centre
  double ambient = 0.35;        // ambient term, 0..1
  double diffuse = 0.75;        // diffuse intensity, 0..1
};

struct RenderRequest {
  MeshId mesh = 0;
  Mat3 K = Mat3::Identity();  // pixels, centre convention (see above)
  int width = 0, height = 0;  // pixels
  Mat3 R = Mat3::Identity();  // object-to-camera rotation, OpenCV axes
  Vec3 t = Vec3::Zero();      // object-to-camera translation, mesh units
  Light light;
  bool want_color = true, want_depth = true, want_mask = true;
};

struct RenderOutput {
  cv::Mat color;  // CV_8UC4 RGBA (empty unless want_color)
  cv::Mat depth;  // CV_32F (empty unless want_depth)
  cv::Mat mask;   // CV_8U (empty unless want_mask)
};

// How colour samples are taken (RendererOptions::antialiasing).
enum class AntiAliasing {
  // Supersampling: f x f sub-pixels per pixel (a regular grid, the pixel divided f ways), f the
  // smallest with f^2 >= msaa_samples (2-4 give 2 x 2, 5-9 give 3 x 3, 10-16 give 4 x 4), drawn
  // single-sampled at f times the resolution and averaged with equal weights. Every fragment is
  // shaded: faster than kMultisample for dense meshes (the LM-O models), slower for objects of
  // few triangles that fill much of the image (README, "Renderer"). f is lowered for images whose
  // side times f exceeds the OpenGL implementation's limit (16384 for llvmpipe).
  kSupersample,
  // OpenGL multisampling with msaa_samples samples (llvmpipe: 4), resolved by a blit; one shaded
  // fragment per pixel; the resolve is premultiplied and rounded to 8 bits before RGB is divided
  // by alpha, so RGB is off by a few levels where alpha is small.
  kMultisample,
};
// "supersample" or "multisample" (views.json, render caches, `grop render --antialias`).
const char* AntiAliasingName(AntiAliasing a);

struct RendererOptions {
  // Colour samples per pixel (1 = no anti-aliasing; see AntiAliasing). Depth and mask are always
  // rendered with one sample at the pixel centre, in a single-sample pass (with msaa_samples 1, the
  // colour's): they are byte-identical whatever msaa_samples and antialiasing.
  int msaa_samples = 4;
  // Largest image side accepted; buffers are kept across renders and grow to the largest size
  // seen so far.
  int max_size = 8192;
  AntiAliasing antialiasing = AntiAliasing::kSupersample;
  // Clear, draw and read back only the pixels that the object's bounding box covers (the rest is
  // filled with the empty values); false renders the whole image. The outputs are the same.
  bool restrict_to_object = true;
  void Check() const;  // throws UsageError
};

class Renderer {
 public:
  virtual ~Renderer() = default;

  // Uploads a mesh (checked with Mesh::Check; throws std::invalid_argument naming the mesh) and
  // returns its handle. The mesh can be freed afterwards.
  virtual MeshId Add(const Mesh& mesh) = 0;
  // Frees the GPU-side copy; unknown ids throw std::invalid_argument. Any order of Add and Remove
  // is fine.
  virtual void Remove(MeshId id) = 0;
  virtual size_t MeshCount() const = 0;

  // Renders one mesh. Throws std::invalid_argument for an unknown mesh, a size outside
  // 1..max_size, a non-finite K/R/t, fx or fy <= 0, or an R that is not a rotation. An object
  // entirely behind the camera gives empty images.
  virtual RenderOutput Render(const RenderRequest& request) = 0;
  // The same, reusing the matrices in *out when their size and type fit (no allocation).
  virtual void Render(const RenderRequest& request, RenderOutput* out) = 0;

  // For provenance: e.g. "osmesa: llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5".
  virtual std::string Description() const = 0;
};

enum class Backend { kOsMesa };

// Creates a renderer with its own context, bound to the calling thread. Throws std::runtime_error
// when the backend cannot create a context.
std::unique_ptr<Renderer> CreateRenderer(Backend backend = Backend::kOsMesa,
                                         const RendererOptions& options = {});

}  // namespace grop::render
