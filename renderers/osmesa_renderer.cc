#include "renderers/osmesa_renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>

#include <cmath>
#include <cstring>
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
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0;
};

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

class OsMesaRenderer final : public Renderer {
 public:
  explicit OsMesaRenderer(const RendererOptions& options) : options_(options) {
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
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples_);
    samples_ = std::min(options_.msaa_samples, std::max(1, static_cast<int>(max_samples_)));
    glGenFramebuffers(1, &fbo_ss_);
    glGenFramebuffers(1, &fbo_ms_);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    description_ = std::string("osmesa: ") +
                   reinterpret_cast<const char*>(glGetString(GL_RENDERER)) + ", OpenGL " +
                   reinterpret_cast<const char*>(glGetString(GL_VERSION)) + ", msaa " +
                   std::to_string(samples_);
    CheckGl("context setup");
  }

  ~OsMesaRenderer() override {
    if (!ctx_) return;
    MakeCurrent();
    for (auto& [id, m] : meshes_) Free(&m);
    meshes_.clear();
    DeleteTargets();
    glDeleteFramebuffers(1, &fbo_ss_);
    glDeleteFramebuffers(1, &fbo_ms_);
    glDeleteProgram(shade_.id);
    glDeleteProgram(depth_.id);
    OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    OSMesaDestroyContext(ctx_);
  }

  MeshId Add(const Mesh& mesh) override {
    mesh.Check();
    MakeCurrent();
    GpuMesh g;
    Vec3f lo, hi;
    mesh.Bounds(&lo, &hi);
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
    if (far <= 0) {  // entirely behind the camera
      if (!out->color.empty()) out->color.setTo(0);
      if (!out->depth.empty()) out->depth.setTo(0);
      if (!out->mask.empty()) out->mask.setTo(0);
      if (!rq.want_depth) out->depth.release();
      return;
    }
    const double near = std::max(zc - 1.01 * g.radius, far * 1e-5);

    MakeCurrent();
    EnsureTargets(w, h);
    SetupUniforms(rq, near, far);

    const bool ms = samples_ > 1;
    const float zero[4] = {0, 0, 0, 0};
    glViewport(0, 0, w, h);
    // The single-sample pass (depth, and colour too without multisampling) is drawn and read back
    // before the multisampled one. In the other order (colour first, then depth into the FBO that
    // the resolve had just written) llvmpipe took longer than the two passes alone: the LM-O duck
    // at 640x480 cost 23.9 ms, against 13.4 ms (colour only) + 2.4 ms (depth only) in the same run
    // (render_bench, "only:"); this order made colour + depth 1.15x (640x480) to 1.3x (256x256)
    // faster, alternating runs of both builds on the loaded 2-core machine.
    const bool single_pass = rq.want_color && !ms;
    if (single_pass || need_depth) {
      glBindFramebuffer(GL_FRAMEBUFFER, fbo_ss_);
      const GLenum both[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
      const GLenum depth_only[] = {GL_NONE, GL_COLOR_ATTACHMENT1};
      glDrawBuffers(2, single_pass ? both : depth_only);
      if (single_pass) glClearBufferfv(GL_COLOR, 0, zero);
      glClearBufferfv(GL_COLOR, 1, zero);
      glClear(GL_DEPTH_BUFFER_BIT);
      Draw(g, single_pass ? shade_ : depth_);
      if (need_depth) {
        glReadBuffer(GL_COLOR_ATTACHMENT1);
        glReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, out->depth.data);
      }
    }
    if (rq.want_color && ms) {
      glBindFramebuffer(GL_FRAMEBUFFER, fbo_ms_);
      const GLenum bufs[] = {GL_COLOR_ATTACHMENT0};
      glDrawBuffers(1, bufs);
      glClearBufferfv(GL_COLOR, 0, zero);
      glClear(GL_DEPTH_BUFFER_BIT);
      Draw(g, shade_);
      glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_ms_);
      glReadBuffer(GL_COLOR_ATTACHMENT0);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_ss_);
      glDrawBuffers(1, bufs);
      glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
      glBindFramebuffer(GL_FRAMEBUFFER, fbo_ss_);
    }
    if (rq.want_color) {
      glReadBuffer(GL_COLOR_ATTACHMENT0);
      glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, out->color.data);
    }
    CheckGl("render");

    if (rq.want_color && ms) Unpremultiply(&out->color);
    if (rq.want_mask) {
      const float* d = out->depth.ptr<float>();
      uint8_t* m = out->mask.ptr<uint8_t>();
      const size_t n = static_cast<size_t>(w) * h;
      for (size_t i = 0; i < n; ++i) m[i] = d[i] > 0.0f ? 255 : 0;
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

  // Resolved MSAA colour is premultiplied by coverage (the clear colour is 0); PNG wants straight
  // alpha, so edge pixels are divided by their alpha.
  static void Unpremultiply(cv::Mat* color) {
    uint8_t* p = color->ptr<uint8_t>();
    const size_t n = color->total();
    for (size_t i = 0; i < n; ++i, p += 4) {
      const unsigned a = p[3];
      if (a == 255 || a == 0) continue;
      for (int c = 0; c < 3; ++c)
        p[c] = static_cast<uint8_t>(std::min(255u, (p[c] * 255u + a / 2) / a));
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

  void EnsureTargets(int w, int h) {
    if (w <= target_w_ && h <= target_h_) return;
    DeleteTargets();
    target_w_ = std::max(w, target_w_);
    target_h_ = std::max(h, target_h_);
    glGenRenderbuffers(5, rb_);
    auto storage = [&](GLuint rb, int samples, GLenum format) {
      glBindRenderbuffer(GL_RENDERBUFFER, rb);
      if (samples > 1)
        glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, target_w_, target_h_);
      else
        glRenderbufferStorage(GL_RENDERBUFFER, format, target_w_, target_h_);
    };
    storage(rb_[0], 1, GL_RGBA8);
    storage(rb_[1], 1, GL_R32F);
    storage(rb_[2], 1, GL_DEPTH_COMPONENT32F);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_ss_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_[0]);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, rb_[1]);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_[2]);
    CheckComplete("single-sample");
    if (samples_ > 1) {
      storage(rb_[3], samples_, GL_RGBA8);
      storage(rb_[4], samples_, GL_DEPTH_COMPONENT32F);
      glBindFramebuffer(GL_FRAMEBUFFER, fbo_ms_);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_[3]);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_[4]);
      CheckComplete("multisample");
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    CheckGl("framebuffer setup");
  }

  void CheckComplete(const char* which) {
    const GLenum s = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (s != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error(std::string("osmesa renderer: ") + which +
                               " framebuffer incomplete (status " + std::to_string(s) + ")");
  }

  void DeleteTargets() {
    if (rb_[0]) glDeleteRenderbuffers(5, rb_);
    std::memset(rb_, 0, sizeof rb_);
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
  GLint max_samples_ = 1;
  int samples_ = 1;
  GLuint fbo_ss_ = 0, fbo_ms_ = 0;
  GLuint rb_[5] = {};
  int target_w_ = 0, target_h_ = 0;
  std::unordered_map<MeshId, GpuMesh> meshes_;
  MeshId next_id_ = 1;
  std::string description_;
};

}  // namespace

std::unique_ptr<Renderer> CreateOsMesaRenderer(const RendererOptions& options) {
  return std::make_unique<OsMesaRenderer>(options);
}

}  // namespace grop::render
