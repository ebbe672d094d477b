#include "renderers/osmesa_renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace grop::render {

namespace {

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_color;
uniform mat4 u_model_view;  // object -> OpenCV camera
uniform mat4 u_proj;        // OpenCV camera -> clip (y not flipped: GL row 0 is image row 0)
uniform mat3 u_normal_mat;
out vec3 v_pos;
out vec3 v_normal;
out vec2 v_uv;
out vec4 v_color;
void main() {
  vec4 p = u_model_view * vec4(a_pos, 1.0);
  v_pos = p.xyz;
  v_normal = u_normal_mat * a_normal;
  v_uv = a_uv;
  v_color = a_color;
  gl_Position = u_proj * p;
}
)";

constexpr const char* kShadeFragment = R"(#version 330 core
in vec3 v_pos;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_color;
uniform int u_color_mode;  // 0 factor, 1 vertex colour, 2 texture * factor
uniform int u_has_normals;
uniform vec4 u_factor;
uniform sampler2D u_tex;
uniform vec3 u_light;  // camera frame
uniform float u_ambient;
uniform float u_diffuse;
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_depth;
void main() {
  vec4 base = u_factor;
  if (u_color_mode == 1) base = v_color;
  else if (u_color_mode == 2) base = texture(u_tex, vec2(v_uv.x, 1.0 - v_uv.y)) * u_factor;
  vec3 n = v_normal;
  if (u_has_normals == 0 || dot(n, n) < 1e-20) n = cross(dFdx(v_pos), dFdy(v_pos));
  n = normalize(n);
  if (dot(n, v_pos) > 0.0) n = -n;
  vec3 l = normalize(u_light - v_pos);
  float shade = u_ambient + u_diffuse * max(dot(n, l), 0.0);
  o_color = vec4(min(base.rgb * shade, vec3(1.0)), 1.0);
  o_depth = v_pos.z;
}
)";

constexpr const char* kDepthFragment = R"(#version 330 core
in vec3 v_pos;
layout(location = 1) out float o_depth;
void main() { o_depth = v_pos.z; }
)";

struct GpuPrimitive {
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLsizei count = 0;
  int color_mode = 0;
  bool has_normals = false;
  Vec4f factor;
  GLuint texture = 0;  // owned by GpuMesh::textures
};

struct GpuMesh {
  std::vector<GpuPrimitive> primitives;
  std::vector<GLuint> textures;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();  // bounding box
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0;
};

// A rectangle of pixels (columns x .. x + w - 1, rows y .. y + h - 1).
struct Rect {
  int x = 0, y = 0, w = 0, h = 0;
  bool Empty() const { return w <= 0 || h <= 0; }
};

// An FBO and its renderbuffers, grown to the largest size asked for.
struct Target {
  GLuint fbo = 0;
  GLuint rb[3] = {};  // RGBA8 colour (attachment 0), R32F camera z (attachment 1), depth buffer
  int w = 0, h = 0;
};

// Sets every pixel of *m outside r to 0.
void ZeroOutside(cv::Mat* m, const Rect& r) {
  if (m->empty()) return;
  if (r.Empty()) {
    m->setTo(0);
    return;
  }
  if (r.y > 0) m->rowRange(0, r.y).setTo(0);
  if (r.y + r.h < m->rows) m->rowRange(r.y + r.h, m->rows).setTo(0);
  if (r.x > 0) (*m)(cv::Rect(0, r.y, r.x, r.h)).setTo(0);
  if (r.x + r.w < m->cols) (*m)(cv::Rect(r.x + r.w, r.y, m->cols - r.x - r.w, r.h)).setTo(0);
}

void CheckGl(const char* where) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%04x", e);
    throw std::runtime_error(std::string("osmesa renderer: OpenGL error ") + buf + " in " + where);
  }
}

GLuint Compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    glDeleteShader(s);
    throw std::runtime_error(std::string("osmesa renderer: shader does not compile: ") + log);
  }
  return s;
}

GLuint Link(const char* vs, const char* fs) {
  const GLuint v = Compile(GL_VERTEX_SHADER, vs), f = Compile(GL_FRAGMENT_SHADER, fs);
  const GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    glDeleteProgram(p);
    throw std::runtime_error(std::string("osmesa renderer: program does not link: ") + log);
  }
  return p;
}

// Uniform locations of a program.
struct Program {
  GLuint id = 0;
  GLint model_view = -1, proj = -1, normal_mat = -1, color_mode = -1, has_normals = -1, factor = -1,
        tex = -1, light = -1, ambient = -1, diffuse = -1;
  void Init(const char* vs, const char* fs) {
    id = Link(vs, fs);
    model_view = glGetUniformLocation(id, "u_model_view");
    proj = glGetUniformLocation(id, "u_proj");
    normal_mat = glGetUniformLocation(id, "u_normal_mat");
    color_mode = glGetUniformLocation(id, "u_color_mode");
    has_normals = glGetUniformLocation(id, "u_has_normals");
    factor = glGetUniformLocation(id, "u_factor");
    tex = glGetUniformLocation(id, "u_tex");
    light = glGetUniformLocation(id, "u_light");
    ambient = glGetUniformLocation(id, "u_ambient");
    diffuse = glGetUniformLocation(id, "u_diffuse");
  }
};

bool Finite(const Mat3& m) {
  return m.allFinite();
}

// Serialises creating, setting up and destroying OSMesa contexts and uploading or freeing meshes
// (buffers, textures) across the process. Mesa 22.3's OSMesa shares one llvmpipe screen among all
// contexts, and two threads creating contexts or compiling and linking GLSL at once race on its
// state: helgrind (valgrind 3.19) reports about a hundred conflicting accesses inside
// OSMesaCreateContextAttribs and glCompileShader/glLinkProgram when RenderViewFolders starts its
// workers, and CI once died there with SIGSEGV (stop 33: `grop make-pairs --protocol synth`,
// before the first object was rendered). Held only for those calls (milliseconds per context or
// mesh); drawing, where the time goes, stays parallel.
std::mutex& ContextLifetimeMutex() {
  static std::mutex mu;
  return mu;
}

class OsMesaRenderer final : public Renderer {
 public:
  explicit OsMesaRenderer(const RendererOptions& options) : options_(options) {
    std::lock_guard<std::mutex> lock(ContextLifetimeMutex());
    // Core profile 4.5 (what Mesa 22.3 gives); 3.3 is all the shaders need.
    for (int minor_major : {45, 33}) {
      const int attribs[] = {OSMESA_FORMAT,
                             OSMESA_RGBA,
                             OSMESA_DEPTH_BITS,
                             0,
                             OSMESA_STENCIL_BITS,
                             0,
                             OSMESA_ACCUM_BITS,
                             0,
                             OSMESA_PROFILE,
                             OSMESA_CORE_PROFILE,
                             OSMESA_CONTEXT_MAJOR_VERSION,
                             minor_major / 10,
                             OSMESA_CONTEXT_MINOR_VERSION,
                             minor_major % 10,
                             0};
      ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
      if (ctx_) break;
    }
    if (!ctx_)
      throw std::runtime_error(
          "osmesa renderer: OSMesaCreateContextAttribs gave no OpenGL 3.3+ core context");
    MakeCurrent();
    shade_.Init(kVertexShader, kShadeFragment);
    depth_.Init(kVertexShader, kDepthFragment);
    GLint max_samples = 1, max_rb = 0, max_viewport[2] = {0, 0};
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_viewport);
    max_target_ = std::min({max_rb, max_viewport[0], max_viewport[1]});
    if (options_.antialiasing == AntiAliasing::kMultisample) {
      samples_ = std::min(options_.msaa_samples, std::max(1, static_cast<int>(max_samples)));
    } else {
      factor_ = SupersamplingFactor(options_.msaa_samples);
    }
    for (Target* t : {&hi_, &lo_, &ms_}) glGenFramebuffers(1, &t->fbo);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    description_ = std::string("osmesa: ") +
                   reinterpret_cast<const char*>(glGetString(GL_RENDERER)) + ", OpenGL " +
                   reinterpret_cast<const char*>(glGetString(GL_VERSION)) +
                   (options_.antialiasing == AntiAliasing::kMultisample
                        ? ", msaa " + std::to_string(samples_)
                        : ", ssaa " + std::to_string(factor_) + "x" + std::to_string(factor_));
    CheckGl("context setup");
  }

  ~OsMesaRenderer() override {
    if (!ctx_) return;
    std::lock_guard<std::mutex> lock(ContextLifetimeMutex());
    MakeCurrent();
    for (auto& [id, m] : meshes_) Free(&m);
    meshes_.clear();
    for (Target* t : {&hi_, &lo_, &ms_}) {
      DeleteRenderbuffers(t);
      glDeleteFramebuffers(1, &t->fbo);
    }
    glDeleteProgram(shade_.id);
    glDeleteProgram(depth_.id);
    OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    OSMesaDestroyContext(ctx_);
  }

  MeshId Add(const Mesh& mesh) override {
    mesh.Check();
    std::lock_guard<std::mutex> lock(ContextLifetimeMutex());  // buffers and textures: see there
    MakeCurrent();
    GpuMesh g;
    Vec3f lo, hi;
    mesh.Bounds(&lo, &hi);
    g.lo = lo.cast<double>();
    g.hi = hi.cast<double>();
    g.center = (0.5 * (lo + hi)).cast<double>();
    for (const auto& p : mesh.primitives)
      for (size_t i = 0; i < p.positions.size(); i += 3) {
        const Eigen::Vector3d v(p.positions[i], p.positions[i + 1], p.positions[i + 2]);
        g.radius = std::max(g.radius, (v - g.center).norm());
      }
    g.radius = std::max(g.radius, 1e-9);
    try {
      std::vector<GLuint> tex_of_material(mesh.materials.size(), 0);
      for (size_t k = 0; k < mesh.materials.size(); ++k) {
        const cv::Mat& t = mesh.materials[k].texture;
        if (t.empty()) continue;
        const cv::Mat c = t.isContinuous() ? t : t.clone();
        GLuint id = 0;
        glGenTextures(1, &id);
        g.textures.push_back(id);
        glBindTexture(GL_TEXTURE_2D, id);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, c.cols, c.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                     c.data);
        glGenerateMipmap(GL_TEXTURE_2D);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
        tex_of_material[k] = id;
      }
      for (const auto& p : mesh.primitives) {
        if (p.indices.empty()) continue;
        GpuPrimitive gp;
        const Material& mat = mesh.materials[p.material];
        gp.factor = mat.factor;
        gp.texture = tex_of_material[p.material];
        gp.color_mode = (gp.texture && !p.uvs.empty()) ? 2 : (!p.colors.empty() ? 1 : 0);
        gp.has_normals = !p.normals.empty();
        gp.count = static_cast<GLsizei>(p.indices.size());
        glGenVertexArrays(1, &gp.vao);
        glBindVertexArray(gp.vao);
        glGenBuffers(1, &gp.vbo);
        glGenBuffers(1, &gp.ebo);
        g.primitives.push_back(gp);  // owned from here on, freed on failure
        const std::vector<float>* arrays[] = {&p.positions, &p.normals, &p.uvs, &p.colors};
        const int comps[] = {3, 3, 2, 4};
        size_t total = 0;
        for (auto* a : arrays) total += a->size() * sizeof(float);
        glBindBuffer(GL_ARRAY_BUFFER, gp.vbo);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(total), nullptr, GL_STATIC_DRAW);
        size_t offset = 0;
        for (int a = 0; a < 4; ++a) {
          const auto& v = *arrays[a];
          if (v.empty()) {
            glDisableVertexAttribArray(a);
            continue;
          }
          const auto bytes = static_cast<GLsizeiptr>(v.size() * sizeof(float));
          glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(offset), bytes, v.data());
          glEnableVertexAttribArray(a);
          glVertexAttribPointer(a, comps[a], GL_FLOAT, GL_FALSE, 0,
                                reinterpret_cast<const void*>(offset));
          offset += static_cast<size_t>(bytes);
        }
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gp.ebo);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                     static_cast<GLsizeiptr>(p.indices.size() * sizeof(uint32_t)), p.indices.data(),
                     GL_STATIC_DRAW);
        glBindVertexArray(0);
      }
      CheckGl("mesh upload");
    } catch (...) {
      Free(&g);
      throw;
    }
    const MeshId id = next_id_++;
    meshes_.emplace(id, std::move(g));
    return id;
  }

  void Remove(MeshId id) override {
    auto it = meshes_.find(id);
    if (it == meshes_.end())
      throw std::invalid_argument("renderer: unknown mesh id " + std::to_string(id));
    std::lock_guard<std::mutex> lock(ContextLifetimeMutex());
    MakeCurrent();
    Free(&it->second);
    meshes_.erase(it);
  }

  size_t MeshCount() const override { return meshes_.size(); }

  RenderOutput Render(const RenderRequest& request) override {
    RenderOutput out;
    Render(request, &out);
    return out;
  }

  void Render(const RenderRequest& rq, RenderOutput* out) override {
    auto it = meshes_.find(rq.mesh);
    if (it == meshes_.end())
      throw std::invalid_argument("renderer: unknown mesh id " + std::to_string(rq.mesh));
    const int w = rq.width, h = rq.height;
    if (w < 1 || h < 1 || w > options_.max_size || h > options_.max_size)
      throw std::invalid_argument("renderer: image size " + std::to_string(w) + "x" +
                                  std::to_string(h) + " outside 1.." +
                                  std::to_string(options_.max_size));
    if (!Finite(rq.K) || !Finite(rq.R) || !rq.t.allFinite() || !rq.light.position.allFinite())
      throw std::invalid_argument("renderer: non-finite K, R, t or light");
    if (rq.K(0, 0) <= 0 || rq.K(1, 1) <= 0 || rq.K(1, 0) != 0 || rq.K(2, 0) != 0 ||
        rq.K(2, 1) != 0 || rq.K(2, 2) != 1)
      throw std::invalid_argument("renderer: K must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
    std::string why;
    if (!IsRotation(rq.R, 1e-5, &why)) throw std::invalid_argument("renderer: R: " + why);

    auto prepare = [&](bool want, cv::Mat* m, int type) {
      if (!want) {
        m->release();
        return;
      }
      if (m->rows != h || m->cols != w || m->type() != type || !m->isContinuous())
        m->create(h, w, type);
    };
    prepare(rq.want_color, &out->color, CV_8UC4);
    const bool need_depth = rq.want_depth || rq.want_mask;
    prepare(need_depth, &out->depth, CV_32F);
    prepare(rq.want_mask, &out->mask, CV_8U);

    const GpuMesh& g = it->second;
    const double zc = (rq.R * g.center + rq.t).z();
    const double far = zc + 1.01 * g.radius + 1e-6;
    // Only the pixels that the object can reach are cleared, drawn and read back; the rest is
    // set to the empty values here. An object entirely behind the camera or outside the image
    // draws nothing.
    Rect box;
    if (far > 0) box = options_.restrict_to_object ? ObjectRect(g, rq) : Rect{0, 0, w, h};
    if (!box.Empty() && (rq.want_color || need_depth)) {
      const double near = std::max(zc - 1.01 * g.radius, far * 1e-5);
      MakeCurrent();
      SetupUniforms(rq, near, far);
      glEnable(GL_SCISSOR_TEST);
      if (options_.antialiasing == AntiAliasing::kMultisample)
        DrawMultisampled(g, rq, box, out);
      else
        DrawSupersampled(g, rq, box, out);
      glDisable(GL_SCISSOR_TEST);
      CheckGl("render");
    }
    ZeroOutside(&out->color, box);
    ZeroOutside(&out->depth, box);
    if (rq.want_mask) {
      ZeroOutside(&out->mask, box);
      for (int y = box.y; y < box.y + box.h; ++y) {
        const float* d = out->depth.ptr<float>(y) + box.x;
        uint8_t* m = out->mask.ptr<uint8_t>(y) + box.x;
        for (int x = 0; x < box.w; ++x) m[x] = d[x] > 0.0f ? 255 : 0;
      }
    }
    if (!rq.want_depth) out->depth.release();
  }

  std::string Description() const override { return description_; }

 private:
  void MakeCurrent() {
    if (OSMesaGetCurrentContext() == ctx_) return;
    // Rendering goes to FBOs; the context's own buffer is a 1x1 placeholder.
    if (!OSMesaMakeCurrent(ctx_, dummy_, GL_UNSIGNED_BYTE, 1, 1))
      throw std::runtime_error("osmesa renderer: OSMesaMakeCurrent failed");
  }

  // f x f sub-pixels per pixel for msaa_samples colour samples: the smallest f with f^2 >= it.
  static int SupersamplingFactor(int samples) {
    int f = 1;
    while (f * f < samples) ++f;
    return f;
  }

  // The pixels that the object's bounding box covers, clamped to the image, with one pixel to
  // spare on each side (rounding); the whole image when the box reaches the camera plane (its
  // projection is then unbounded). Empty when the box projects outside the image. Pixel column
  // i (K's convention) spans u in [i - 0.5, i + 0.5].
  static Rect ObjectRect(const GpuMesh& g, const RenderRequest& rq) {
    const Rect full{0, 0, rq.width, rq.height};
    const Mat3& K = rq.K;
    double u0 = HUGE_VAL, u1 = -HUGE_VAL, v0 = HUGE_VAL, v1 = -HUGE_VAL;
    for (int i = 0; i < 8; ++i) {
      const Vec3 p((i & 1) ? g.hi.x() : g.lo.x(), (i & 2) ? g.hi.y() : g.lo.y(),
                   (i & 4) ? g.hi.z() : g.lo.z());
      const Vec3 x = rq.R * p + rq.t;
      if (!(x.z() > 0)) return full;
      const double u = (K(0, 0) * x.x() + K(0, 1) * x.y()) / x.z() + K(0, 2);
      const double v = K(1, 1) * x.y() / x.z() + K(1, 2);
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    const double x0 = std::max(0.0, std::ceil(u0 - 0.5) - 1);
    const double x1 = std::min(rq.width - 1.0, std::floor(u1 + 0.5) + 1);
    const double y0 = std::max(0.0, std::ceil(v0 - 0.5) - 1);
    const double y1 = std::min(rq.height - 1.0, std::floor(v1 + 0.5) + 1);
    if (!(x0 <= x1 && y0 <= y1)) return {};
    const int x = static_cast<int>(x0), y = static_cast<int>(y0);
    return {x, y, static_cast<int>(x1) - x + 1, static_cast<int>(y1) - y + 1};
  }

  // Reads rectangle r of the bound read framebuffer's `attachment` into dst, whose rows are
  // row_length pixels apart.
  static void ReadRect(GLenum attachment, const Rect& r, GLenum format, GLenum type, void* dst,
                       int row_length) {
    glReadBuffer(attachment);
    glPixelStorei(GL_PACK_ROW_LENGTH, row_length);
    glReadPixels(r.x, r.y, r.w, r.h, format, type, dst);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  }

  // Binds t as the framebuffer, with a viewport of the whole w x h image (so that every pixel is
  // rasterised exactly as in a full-frame render) and a scissor of r.
  static void BindTarget(const Target& t, int w, int h, const Rect& r) {
    glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    glViewport(0, 0, w, h);
    glScissor(r.x, r.y, r.w, r.h);
  }

  // Supersampling: colour is drawn single-sampled at f times the resolution (pixel (i, j)'s
  // sub-pixels are (f i + a, f j + b), 0 <= a, b < f, of a viewport f times the image's, so the
  // sub-pixel grid is the pixel grid divided f ways) and box-averaged here. Camera z comes from a
  // single-sample pass at the image's resolution (without supersampling, the same pass as
  // colour), so depth and mask are byte-identical whatever msaa_samples. Taking them from the
  // centre sub-pixel of a 3 x 3 grid (the pixel centre) in the colour pass was tried (the LM-O duck
  // at 640x480: 6.5 ms, against 5.9 ms for that colour pass alone and 2.4 ms for the depth pass
  // alone, same run), but llvmpipe snaps vertices to 1/256 of a (sub-)pixel, so that depth
  // differed from the single-sample render's in the last bits (relative 1e-6, up to 4e-4) at about
  // half the pixels, and the mask at about 1 pixel in 3,000.
  void DrawSupersampled(const GpuMesh& g, const RenderRequest& rq, const Rect& box,
                        RenderOutput* out) {
    const int w = rq.width, h = rq.height;
    int f = factor_;
    while (f > 1 && (w * f > max_target_ || h * f > max_target_)) --f;
    const bool color = rq.want_color, depth = !out->depth.empty();
    const float zero[4] = {0, 0, 0, 0};
    const GLenum none = GL_NONE, att0 = GL_COLOR_ATTACHMENT0, att1 = GL_COLOR_ATTACHMENT1;
    if (f == 1) {
      EnsureTarget(&hi_, w, h, 1, "single-sample");
      BindTarget(hi_, w, h, box);
      const GLenum bufs[] = {color ? att0 : none, depth ? att1 : none};
      glDrawBuffers(2, bufs);
      if (color) glClearBufferfv(GL_COLOR, 0, zero);
      if (depth) glClearBufferfv(GL_COLOR, 1, zero);
      glClear(GL_DEPTH_BUFFER_BIT);
      Draw(g, color ? shade_ : depth_);
      if (color)
        ReadRect(att0, box, GL_RGBA, GL_UNSIGNED_BYTE, out->color.ptr<uint8_t>(box.y) + 4 * box.x,
                 w);
      if (depth) ReadRect(att1, box, GL_RED, GL_FLOAT, out->depth.ptr<float>(box.y) + box.x, w);
      return;
    }
    // Depth first, read back before the colour pass is drawn. Drawing both before either read
    // back (so that llvmpipe rasterises one while this thread bins the other) was not faster:
    // 0.8-1.0x on the LM-O duck and can and a procedural object (alternating runs).
    if (depth) {
      EnsureTarget(&lo_, w, h, 1, "single-sample depth");
      BindTarget(lo_, w, h, box);
      const GLenum bufs[] = {none, att1};
      glDrawBuffers(2, bufs);
      glClearBufferfv(GL_COLOR, 1, zero);
      glClear(GL_DEPTH_BUFFER_BIT);
      Draw(g, depth_);
      ReadRect(att1, box, GL_RED, GL_FLOAT, out->depth.ptr<float>(box.y) + box.x, w);
    }
    if (color) {
      const Rect sub{box.x * f, box.y * f, box.w * f, box.h * f};
      EnsureTarget(&hi_, w * f, h * f, 1, "supersampled");
      BindTarget(hi_, w * f, h * f, sub);
      const GLenum bufs[] = {att0, none};
      glDrawBuffers(2, bufs);
      glClearBufferfv(GL_COLOR, 0, zero);
      glClear(GL_DEPTH_BUFFER_BIT);
      Draw(g, shade_);
      sub_color_.resize(4 * static_cast<size_t>(sub.w) * sub.h);
      ReadRect(att0, sub, GL_RGBA, GL_UNSIGNED_BYTE, sub_color_.data(), sub.w);
      BoxAverage(sub_color_.data(), box, f, &out->color);
    }
  }

  // Averages f x f sub-pixels (RGBA, rows of box.w * f) into the pixels of box in *color. A
  // sub-pixel is covered when its alpha is 255 (drawn) and empty with 0 (cleared); the pixel's
  // alpha is the covered fraction and its RGB the mean of the covered sub-pixels (straight
  // alpha, as renderer.h promises), both rounded to nearest.
  static void BoxAverage(const uint8_t* sub, const Rect& box, int f, cv::Mat* color) {
    const size_t stride = 4 * static_cast<size_t>(box.w) * f;
    const unsigned ff = static_cast<unsigned>(f * f);
    for (int y = 0; y < box.h; ++y) {
      uint8_t* d = color->ptr<uint8_t>(box.y + y) + 4 * box.x;
      const uint8_t* row = sub + static_cast<size_t>(y) * f * stride;
      for (int x = 0; x < box.w; ++x, d += 4) {
        unsigned r = 0, gr = 0, b = 0, covered = 0;
        for (int sy = 0; sy < f; ++sy) {
          const uint8_t* s = row + sy * stride + 4 * static_cast<size_t>(x) * f;
          for (int sx = 0; sx < f; ++sx, s += 4) {
            r += s[0], gr += s[1], b += s[2];
            covered += s[3] != 0;
          }
        }
        if (covered == 0) {
          d[0] = d[1] = d[2] = d[3] = 0;
          continue;
        }
        d[0] = static_cast<uint8_t>((r + covered / 2) / covered);
        d[1] = static_cast<uint8_t>((gr + covered / 2) / covered);
        d[2] = static_cast<uint8_t>((b + covered / 2) / covered);
        d[3] = static_cast<uint8_t>((255 * covered + ff / 2) / ff);
      }
    }
  }

  // GL multisampling: depth (and colour without multisampling) in a single-sample pass, then
  // colour drawn into a multisampled FBO and resolved with a blit.
  void DrawMultisampled(const GpuMesh& g, const RenderRequest& rq, const Rect& box,
                        RenderOutput* out) {
    const int w = rq.width, h = rq.height;
    const bool ms = samples_ > 1, need_depth = !out->depth.empty();
    const float zero[4] = {0, 0, 0, 0};
    EnsureTarget(&hi_, w, h, 1, "single-sample");
    // The single-sample pass (depth, and colour too without multisampling) is drawn and read back
    // before the multisampled one. In the other order (colour first, then depth into the FBO that
    // the resolve had just written) llvmpipe took longer than the two passes alone: the LM-O duck
    // at 640x480 cost 23.9 ms, against 13.4 ms (colour only) + 2.4 ms (depth only) in the same run
    // (render_bench, "only:"); this order made colour + depth 1.15x (640x480) to 1.3x (256x256)
    // faster, alternating runs of both builds on the loaded 2-core machine.
    const bool single_pass = rq.want_color && !ms;
    if (single_pass || need_depth) {
      BindTarget(hi_, w, h, box);
      const GLenum both[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
      const GLenum depth_only[] = {GL_NONE, GL_COLOR_ATTACHMENT1};
      glDrawBuffers(2, single_pass ? both : depth_only);
      if (single_pass) glClearBufferfv(GL_COLOR, 0, zero);
      glClearBufferfv(GL_COLOR, 1, zero);
      glClear(GL_DEPTH_BUFFER_BIT);
      Draw(g, single_pass ? shade_ : depth_);
      if (need_depth)
        ReadRect(GL_COLOR_ATTACHMENT1, box, GL_RED, GL_FLOAT, out->depth.ptr<float>(box.y) + box.x,
                 w);
    }
    if (rq.want_color && ms) {
      EnsureTarget(&ms_, w, h, samples_, "multisample");
      BindTarget(ms_, w, h, box);
      const GLenum bufs[] = {GL_COLOR_ATTACHMENT0};
      glDrawBuffers(1, bufs);
      glClearBufferfv(GL_COLOR, 0, zero);
      glClear(GL_DEPTH_BUFFER_BIT);
      Draw(g, shade_);
      glBindFramebuffer(GL_READ_FRAMEBUFFER, ms_.fbo);
      glReadBuffer(GL_COLOR_ATTACHMENT0);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, hi_.fbo);
      glDrawBuffers(1, bufs);
      const int x1 = box.x + box.w, y1 = box.y + box.h;
      glBlitFramebuffer(box.x, box.y, x1, y1, box.x, box.y, x1, y1, GL_COLOR_BUFFER_BIT,
                        GL_NEAREST);
      glBindFramebuffer(GL_FRAMEBUFFER, hi_.fbo);
    }
    if (rq.want_color) {
      ReadRect(GL_COLOR_ATTACHMENT0, box, GL_RGBA, GL_UNSIGNED_BYTE,
               out->color.ptr<uint8_t>(box.y) + 4 * box.x, w);
      if (ms) Unpremultiply(&out->color, box);
    }
  }

  // Resolved MSAA colour is premultiplied by coverage (the clear colour is 0); PNG wants straight
  // alpha, so edge pixels are divided by their alpha.
  static void Unpremultiply(cv::Mat* color, const Rect& box) {
    for (int y = box.y; y < box.y + box.h; ++y) {
      uint8_t* p = color->ptr<uint8_t>(y) + 4 * box.x;
      for (int x = 0; x < box.w; ++x, p += 4) {
        const unsigned a = p[3];
        if (a == 255 || a == 0) continue;
        for (int c = 0; c < 3; ++c)
          p[c] = static_cast<uint8_t>(std::min(255u, (p[c] * 255u + a / 2) / a));
      }
    }
  }

  void SetupUniforms(const RenderRequest& rq, double n, double f) {
    const Mat3& K = rq.K;
    const double W = rq.width, H = rq.height;
    Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
    P(0, 0) = 2 * K(0, 0) / W;
    P(0, 1) = 2 * K(0, 1) / W;
    P(0, 2) = (2 * K(0, 2) + 1) / W - 1;
    P(1, 1) = 2 * K(1, 1) / H;
    P(1, 2) = (2 * K(1, 2) + 1) / H - 1;
    P(2, 2) = (f + n) / (f - n);
    P(2, 3) = -2 * f * n / (f - n);
    P(3, 2) = 1;
    Eigen::Matrix4d MV = Eigen::Matrix4d::Identity();
    MV.topLeftCorner<3, 3>() = rq.R;
    MV.topRightCorner<3, 1>() = rq.t;
    const Vec3 light =
        rq.light.in_camera_frame ? rq.light.position : Vec3(rq.R * rq.light.position + rq.t);
    // Row-major float copies, uploaded with transpose = GL_TRUE.
    Eigen::Matrix<float, 4, 4, Eigen::RowMajor> pf = P.cast<float>(), mvf = MV.cast<float>();
    Eigen::Matrix<float, 3, 3, Eigen::RowMajor> nf = rq.R.cast<float>();
    const Eigen::Vector3f lf = light.cast<float>();
    for (Program* p : {&shade_, &depth_}) {
      glUseProgram(p->id);
      glUniformMatrix4fv(p->proj, 1, GL_TRUE, pf.data());
      glUniformMatrix4fv(p->model_view, 1, GL_TRUE, mvf.data());
      if (p->normal_mat >= 0) glUniformMatrix3fv(p->normal_mat, 1, GL_TRUE, nf.data());
      if (p->light >= 0) glUniform3fv(p->light, 1, lf.data());
      if (p->ambient >= 0) glUniform1f(p->ambient, static_cast<float>(rq.light.ambient));
      if (p->diffuse >= 0) glUniform1f(p->diffuse, static_cast<float>(rq.light.diffuse));
      if (p->tex >= 0) glUniform1i(p->tex, 0);
    }
  }

  void Draw(const GpuMesh& g, const Program& prog) {
    glUseProgram(prog.id);
    glActiveTexture(GL_TEXTURE0);
    for (const GpuPrimitive& p : g.primitives) {
      if (prog.color_mode >= 0) {
        glUniform1i(prog.color_mode, p.color_mode);
        glUniform1i(prog.has_normals, p.has_normals ? 1 : 0);
        glUniform4fv(prog.factor, 1, p.factor.data());
        glBindTexture(GL_TEXTURE_2D, p.color_mode == 2 ? p.texture : 0);
      }
      glBindVertexArray(p.vao);
      // Constant values of absent attributes (current generic attribute state).
      glVertexAttrib3f(1, 0, 0, 0);
      glVertexAttrib2f(2, 0, 0);
      glVertexAttrib4f(3, 1, 1, 1, 1);
      glDrawElements(GL_TRIANGLES, p.count, GL_UNSIGNED_INT, nullptr);
    }
    glBindVertexArray(0);
  }

  // Grows t's renderbuffers to at least w x h (samples > 1: multisampled, colour and depth
  // buffer only; else RGBA8 colour, R32F camera z and a depth buffer).
  void EnsureTarget(Target* t, int w, int h, int samples, const char* which) {
    if (w <= t->w && h <= t->h) return;
    DeleteRenderbuffers(t);
    t->w = std::max(w, t->w);
    t->h = std::max(h, t->h);
    glGenRenderbuffers(3, t->rb);
    auto storage = [&](GLuint rb, GLenum format) {
      glBindRenderbuffer(GL_RENDERBUFFER, rb);
      if (samples > 1)
        glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, t->w, t->h);
      else
        glRenderbufferStorage(GL_RENDERBUFFER, format, t->w, t->h);
    };
    storage(t->rb[0], GL_RGBA8);
    if (samples == 1) storage(t->rb[1], GL_R32F);
    storage(t->rb[2], GL_DEPTH_COMPONENT32F);
    glBindFramebuffer(GL_FRAMEBUFFER, t->fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t->rb[0]);
    if (samples == 1)
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, t->rb[1]);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t->rb[2]);
    CheckComplete(which);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    CheckGl("framebuffer setup");
  }

  void CheckComplete(const char* which) {
    const GLenum s = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (s != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error(std::string("osmesa renderer: ") + which +
                               " framebuffer incomplete (status " + std::to_string(s) + ")");
  }

  static void DeleteRenderbuffers(Target* t) {
    if (t->rb[0]) glDeleteRenderbuffers(3, t->rb);
    std::memset(t->rb, 0, sizeof t->rb);
    t->w = t->h = 0;
  }

  static void Free(GpuMesh* g) {
    for (auto& p : g->primitives) {
      glDeleteVertexArrays(1, &p.vao);
      glDeleteBuffers(1, &p.vbo);
      glDeleteBuffers(1, &p.ebo);
    }
    if (!g->textures.empty())
      glDeleteTextures(static_cast<GLsizei>(g->textures.size()), g->textures.data());
    g->primitives.clear();
    g->textures.clear();
  }

  RendererOptions options_;
  OSMesaContext ctx_ = nullptr;
  uint8_t dummy_[16] = {};
  Program shade_, depth_;
  int max_target_ = 0;  // largest renderbuffer and viewport side
  int samples_ = 1;     // GL multisampling: samples per pixel
  int factor_ = 1;      // supersampling: f x f sub-pixels per pixel
  // hi_: colour at f times the resolution, or (f = 1, and GL multisampling) single-sample colour
  // and camera z; lo_: single-sample camera z with f > 1; ms_: multisampled colour.
  Target hi_, lo_, ms_;
  std::vector<uint8_t> sub_color_;  // supersampled colour read back
  std::unordered_map<MeshId, GpuMesh> meshes_;
  MeshId next_id_ = 1;
  std::string description_;
};

}  // namespace

std::unique_ptr<Renderer> CreateOsMesaRenderer(const RendererOptions& options) {
  return std::make_unique<OsMesaRenderer>(options);
}

}  // namespace grop::render
