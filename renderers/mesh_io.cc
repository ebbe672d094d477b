#include "renderers/mesh_io.h"

#include <assimp/GltfMaterial.h>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "grop/error.h"
#include "grop/files.h"

namespace grop::render {

namespace fs = std::filesystem;

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Any 8/16-bit grey, RGB(A) OpenCV image (BGR order) as CV_8UC4 RGBA.
cv::Mat ToRgba8(const cv::Mat& in) {
  if (in.empty()) return {};
  cv::Mat m = in;
  if (m.depth() == CV_16U)
    m.convertTo(m, CV_8U, 1.0 / 257.0);
  else if (m.depth() != CV_8U)
    m.convertTo(m, CV_8U, 255.0);
  cv::Mat out;
  switch (m.channels()) {
    case 1:
      cv::cvtColor(m, out, cv::COLOR_GRAY2RGBA);
      break;
    case 3:
      cv::cvtColor(m, out, cv::COLOR_BGR2RGBA);
      break;
    case 4:
      cv::cvtColor(m, out, cv::COLOR_BGRA2RGBA);
      break;
    default:
      return {};
  }
  return out;
}

// glTF's JSON (from .gltf, or the first chunk of .glb); empty when it cannot be found.
std::string GltfJson(const fs::path& path, const std::string& ext) {
  std::string bytes;
  try {
    bytes = ReadFile(path);
  } catch (const IoError&) {
    return "";
  }
  if (ext == ".gltf") return bytes;
  if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0) return "";
  uint32_t len = 0, type = 0;
  std::memcpy(&len, bytes.data() + 12, 4);
  std::memcpy(&type, bytes.data() + 16, 4);
  if (type != 0x4E4F534Au || 20 + static_cast<size_t>(len) > bytes.size()) return "";
  return bytes.substr(20, len);
}

// Unsupported glTF extensions, named before Assimp gives a vaguer message.
void CheckGltfExtensions(const fs::path& path, const std::string& ext) {
  const std::string text = GltfJson(path, ext);
  if (text.empty()) return;
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return;
  std::vector<std::string> used;
  for (const char* key : {"extensionsUsed", "extensionsRequired"})
    if (auto it = j.find(key); it != j.end() && it->is_array())
      for (const auto& e : *it)
        if (e.is_string()) used.push_back(e.get<std::string>());
  bool ktx2 = std::find(used.begin(), used.end(), "KHR_texture_basisu") != used.end();
  if (auto it = j.find("images"); it != j.end() && it->is_array())
    for (const auto& im : *it)
      if (im.is_object() && im.value("mimeType", "") == "image/ktx2") ktx2 = true;
  if (std::find(used.begin(), used.end(), "KHR_draco_mesh_compression") != used.end())
    throw FormatError(path.string(), "",
                      "Draco-compressed glTF (KHR_draco_mesh_compression) is not supported by "
                      "this build of Assimp; decompress it first (e.g. gltf-transform copy)");
  if (ktx2)
    throw FormatError(path.string(), "",
                      "KTX2/Basis textures (KHR_texture_basisu) are not supported; convert them "
                      "to PNG or JPEG first");
}

class TextureLoader {
 public:
  TextureLoader(const aiScene* scene, fs::path file, std::function<void(const std::string&)> warn)
      : scene_(scene), file_(std::move(file)), warn_(std::move(warn)) {}

  cv::Mat Load(const std::string& ref) {
    if (auto it = cache_.find(ref); it != cache_.end()) return it->second;
    cv::Mat m = Decode(ref);
    cache_[ref] = m;
    return m;
  }

 private:
  cv::Mat Decode(const std::string& ref) {
    if (const aiTexture* t = scene_->GetEmbeddedTexture(ref.c_str())) {
      cv::Mat m;
      if (t->mHeight == 0) {
        const cv::Mat buf(1, static_cast<int>(t->mWidth), CV_8U, const_cast<aiTexel*>(t->pcData));
        m = ToRgba8(cv::imdecode(buf, cv::IMREAD_UNCHANGED));
      } else {  // raw aiTexel: b, g, r, a
        const cv::Mat bgra(static_cast<int>(t->mHeight), static_cast<int>(t->mWidth), CV_8UC4,
                           const_cast<aiTexel*>(t->pcData));
        m = ToRgba8(bgra);
      }
      if (m.empty())
        warn_(file_.string() + ": embedded texture '" + ref +
              "' cannot be decoded; using the material colour");
      return m;
    }
    std::string rel = ref;
    std::replace(rel.begin(), rel.end(), '\\', '/');
    const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : file_.parent_path() / rel;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) {
      warn_(file_.string() + ": texture '" + ref + "' not found; using the material colour");
      return {};
    }
    cv::Mat m = ToRgba8(cv::imread(p.string(), cv::IMREAD_UNCHANGED));
    if (m.empty())
      warn_(file_.string() + ": texture '" + ref +
            "' cannot be decoded; using the material colour");
    return m;
  }

  const aiScene* scene_;
  fs::path file_;
  std::function<void(const std::string&)> warn_;
  std::map<std::string, cv::Mat> cache_;
};

Material ConvertMaterial(const aiMaterial* am, TextureLoader* textures) {
  Material m;
  aiString name;
  if (am->Get(AI_MATKEY_NAME, name) == AI_SUCCESS) m.name = name.C_Str();
  aiColor4D base;
  const bool has_base = am->Get(AI_MATKEY_BASE_COLOR, base) == AI_SUCCESS;
  aiColor4D diffuse;
  const bool has_diffuse = am->Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) == AI_SUCCESS;
  aiString path;
  bool textured = false;
  for (aiTextureType type : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE})
    if (am->GetTextureCount(type) > 0 && am->GetTexture(type, 0, &path) == AI_SUCCESS) {
      m.texture = textures->Load(path.C_Str());
      textured = true;
      break;
    }
  if (has_base)
    m.factor = Vec4f(base.r, base.g, base.b, base.a);
  else if (textured)
    m.factor = Vec4f(1, 1, 1, 1);
  else if (has_diffuse)
    m.factor = Vec4f(diffuse.r, diffuse.g, diffuse.b, 1);
  m.factor[3] = 1;
  return m;
}

// Assimp 5.2's PLY reader loops forever on some malformed headers: check the header first.
void CheckPlyHeader(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  std::string line;
  if (!std::getline(f, line) || line.rfind("ply", 0) != 0)
    throw FormatError(path.string(), "", "corrupt PLY: the file does not start with 'ply'");
  for (int n = 0; n < 100000 && std::getline(f, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "end_header") return;
    if (key != "format" && key != "comment" && key != "obj_info" && key != "element" &&
        key != "property" && !key.empty())
      throw FormatError(path.string(), "",
                        "corrupt PLY header: unexpected line '" + line.substr(0, 40) + "'");
  }
  throw FormatError(path.string(), "", "corrupt PLY header: no end_header");
}

}  // namespace

bool IsMeshFile(const fs::path& path) {
  const std::string e = Lower(path.extension().string());
  return e == ".obj" || e == ".ply" || e == ".glb" || e == ".gltf" || e == ".dae";
}

LoadedMesh LoadMesh(const fs::path& path, const MeshLoadOptions& options) {
  const std::string file = path.string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError(file + ": no such mesh file");
  if (!IsMeshFile(path))
    throw FormatError(file, "", "not a mesh file this renderer reads (OBJ, PLY, GLB, glTF, DAE)");
  const std::string ext = Lower(path.extension().string());
  if (ext == ".glb" || ext == ".gltf") CheckGltfExtensions(path, ext);
  if (ext == ".ply") CheckPlyHeader(path);

  Assimp::Importer importer;
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_GenSmoothNormals | aiProcess_PreTransformVertices |
                         aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(file, flags);
  if (!scene && std::string(importer.GetErrorString()).find("does not report the LINE flag") !=
                    std::string::npos) {
    // Assimp's OBJ importer puts a two-index face ("f a b", a line without area) into a polygon
    // mesh without flagging it (22 of Debian's 820 sweethome3d-furniture models), which
    // validation rightly refuses. Read such a file raw, set each mesh's primitive types from its
    // faces (the one thing the importer left out; only the faces' index counts are read), then
    // run the same steps with validation first, as ApplyPostProcessing orders them, so that every
    // face is checked before any step reads its indices. FindDegenerates drops the faces whose
    // indices are fewer than three or repeat (not its small-area test, which would drop real
    // triangles of small meshes); SortByPType removes the point and line meshes. Only this case:
    // every file that loaded before loads exactly as before.
    importer.SetPropertyBool(AI_CONFIG_PP_FD_REMOVE, true);
    importer.SetPropertyBool(AI_CONFIG_PP_FD_CHECKAREA, false);
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                                aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    if (const aiScene* raw = importer.ReadFile(file, 0)) {
      // The importer owns the scene; its post-processing steps edit it the same way.
      aiScene* edit = const_cast<aiScene*>(raw);
      for (unsigned k = 0; k < edit->mNumMeshes; ++k) {
        aiMesh* m = edit->mMeshes[k];
        unsigned types = 0;
        for (unsigned f = 0; f < m->mNumFaces; ++f) {
          const unsigned n = m->mFaces[f].mNumIndices;
          types |= n == 1   ? aiPrimitiveType_POINT
                   : n == 2 ? aiPrimitiveType_LINE
                   : n == 3 ? aiPrimitiveType_TRIANGLE
                            : aiPrimitiveType_POLYGON;
        }
        m->mPrimitiveTypes = types;
      }
      scene = importer.ApplyPostProcessing(flags | aiProcess_FindDegenerates);
    }
  }
  if (!scene) {
    std::string why = importer.GetErrorString();
    std::replace(why.begin(), why.end(), '\n', ' ');
    // ("No meshes remaining", "orphaned": the cleanup above removed every face of a file of
    // points or lines only.)
    if (why.find("contains no faces") != std::string::npos ||
        why.find("No meshes remaining") != std::string::npos ||
        why.find("all meshes are orphaned") != std::string::npos)
      throw FormatError(file, "", "no triangles (only points or lines, or empty)");
    throw FormatError(file, "", "cannot read mesh: " + (why.empty() ? "unknown error" : why));
  }
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)
    throw FormatError(file, "", "cannot read mesh: Assimp marked the scene incomplete");
  return MeshFromScene(*scene, path, options);
}

LoadedMesh MeshFromScene(const aiScene& ai, const fs::path& path, const MeshLoadOptions& options) {
  const std::string file = path.string();
  const aiScene* scene = &ai;
  LoadedMesh out;
  auto warn = [&](const std::string& w) {
    out.warnings.push_back(w);
    if (options.warn)
      options.warn(w);
    else
      std::cerr << "grop: warning: " << w << "\n";
  };

  Mesh& mesh = out.mesh;
  mesh.name = file;
  TextureLoader textures(scene, path, warn);
  for (unsigned i = 0; i < scene->mNumMaterials; ++i)
    mesh.materials.push_back(ConvertMaterial(scene->mMaterials[i], &textures));
  if (mesh.materials.empty()) mesh.materials.emplace_back();

  for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
    const aiMesh* am = scene->mMeshes[k];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    Primitive p;
    p.material =
        am->mMaterialIndex < mesh.materials.size() ? static_cast<int>(am->mMaterialIndex) : 0;
    const unsigned n = am->mNumVertices;
    p.positions.reserve(3 * n);
    for (unsigned v = 0; v < n; ++v)
      for (int c = 0; c < 3; ++c) p.positions.push_back(am->mVertices[v][c]);
    if (am->HasNormals())
      for (unsigned v = 0; v < n; ++v)
        for (int c = 0; c < 3; ++c) p.normals.push_back(am->mNormals[v][c]);
    if (am->HasTextureCoords(0))
      for (unsigned v = 0; v < n; ++v) {
        p.uvs.push_back(am->mTextureCoords[0][v].x);
        p.uvs.push_back(am->mTextureCoords[0][v].y);
      }
    if (am->HasVertexColors(0))
      for (unsigned v = 0; v < n; ++v) {
        const aiColor4D& c = am->mColors[0][v];
        p.colors.insert(p.colors.end(), {c.r, c.g, c.b, c.a});
      }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      p.indices.insert(p.indices.end(), face.mIndices, face.mIndices + 3);
    }
    if (!p.indices.empty()) mesh.primitives.push_back(std::move(p));
  }
  if (mesh.TriangleCount() == 0)
    throw FormatError(file, "", "no triangles (only points or lines, or empty)");
  // Materials whose texture was lost render with their colour (already warned); keep the factor
  // the file gave for textured materials, which is 1 for non-glTF files: use diffuse instead.
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    Material& m = mesh.materials[i];
    aiColor4D d, b;
    const aiMaterial* am = scene->mMaterials[i];
    if (m.texture.empty() && am->Get(AI_MATKEY_BASE_COLOR, b) != AI_SUCCESS &&
        am->Get(AI_MATKEY_COLOR_DIFFUSE, d) == AI_SUCCESS)
      m.factor = Vec4f(d.r, d.g, d.b, 1);
  }
  try {
    mesh.Check();
  } catch (const std::invalid_argument& e) {
    throw FormatError("", "", e.what());
  }
  if (options.normalize) {
    out.normalization = UnitCubeNormalization(mesh);
    mesh.Transform(out.normalization.scale, out.normalization.center);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Writing.

namespace {

std::string PngBytes(const cv::Mat& rgba) {
  cv::Mat bgra;
  cv::cvtColor(rgba, bgra, cv::COLOR_RGBA2BGRA);
  std::vector<uint8_t> buf;
  if (!cv::imencode(".png", bgra, buf)) throw IoError("cannot encode a texture as PNG");
  return std::string(buf.begin(), buf.end());
}

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

void SaveGlb(const Mesh& mesh, const fs::path& path) {
  using nlohmann::ordered_json;
  std::string bin;
  ordered_json views = ordered_json::array(), accessors = ordered_json::array();
  auto add_view = [&](const void* data, size_t bytes, int target) {
    while (bin.size() % 4) bin.push_back('\0');
    ordered_json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target) v["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    views.push_back(v);
    return static_cast<int>(views.size()) - 1;
  };
  auto add_accessor = [&](const std::vector<float>& v, int comps, const char* type) {
    const int view = add_view(v.data(), v.size() * sizeof(float), 34962);
    ordered_json a = {
        {"bufferView", view}, {"componentType", 5126}, {"count", v.size() / comps}, {"type", type}};
    if (comps == 3 && std::string(type) == "VEC3") {
      std::vector<float> lo(3, INFINITY), hi(3, -INFINITY);
      for (size_t i = 0; i < v.size(); ++i) {
        lo[i % 3] = std::min(lo[i % 3], v[i]);
        hi[i % 3] = std::max(hi[i % 3], v[i]);
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors.push_back(a);
    return static_cast<int>(accessors.size()) - 1;
  };
  ordered_json images = ordered_json::array(), textures = ordered_json::array(),
               materials = ordered_json::array(), prims = ordered_json::array();
  for (const Material& m : mesh.materials) {
    ordered_json pbr = {{"baseColorFactor", {m.factor[0], m.factor[1], m.factor[2], m.factor[3]}},
                        {"metallicFactor", 0.0},
                        {"roughnessFactor", 1.0}};
    if (!m.texture.empty()) {
      const std::string png = PngBytes(m.texture);
      images.push_back(
          {{"bufferView", add_view(png.data(), png.size(), 0)}, {"mimeType", "image/png"}});
      textures.push_back({{"sampler", 0}, {"source", images.size() - 1}});
      pbr["baseColorTexture"] = {{"index", textures.size() - 1}};
    }
    materials.push_back({{"name", m.name}, {"pbrMetallicRoughness", pbr}});
  }
  for (const Primitive& p : mesh.primitives) {
    ordered_json attr;
    attr["POSITION"] = add_accessor(p.positions, 3, "VEC3");
    if (!p.normals.empty()) attr["NORMAL"] = add_accessor(p.normals, 3, "VEC3");
    if (!p.uvs.empty()) {
      std::vector<float> uv = p.uvs;  // glTF's v points down from the image's top
      for (size_t i = 1; i < uv.size(); i += 2) uv[i] = 1.0f - uv[i];
      attr["TEXCOORD_0"] = add_accessor(uv, 2, "VEC2");
    }
    if (!p.colors.empty()) attr["COLOR_0"] = add_accessor(p.colors, 4, "VEC4");
    const int iv = add_view(p.indices.data(), p.indices.size() * 4, 34963);
    accessors.push_back({{"bufferView", iv},
                         {"componentType", 5125},
                         {"count", p.indices.size()},
                         {"type", "SCALAR"}});
    prims.push_back({{"attributes", attr},
                     {"indices", accessors.size() - 1},
                     {"material", p.material},
                     {"mode", 4}});
  }
  while (bin.size() % 4) bin.push_back('\0');
  ordered_json doc = {{"asset", {{"version", "2.0"}, {"generator", "grop"}}},
                      {"scene", 0},
                      {"scenes", {{{"nodes", {0}}}}},
                      {"nodes", {{{"mesh", 0}, {"name", mesh.name}}}},
                      {"meshes", {{{"primitives", prims}}}},
                      {"materials", materials}};
  if (!textures.empty()) {
    doc["textures"] = textures;
    doc["images"] = images;
    doc["samplers"] = {
        {{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 10497}, {"wrapT", 10497}}};
  }
  doc["accessors"] = accessors;
  doc["bufferViews"] = views;
  doc["buffers"] = {{{"byteLength", bin.size()}}};
  std::string json = doc.dump();
  while (json.size() % 4) json.push_back(' ');
  std::string out;
  auto u32 = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  out.append("glTF");
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  u32(static_cast<uint32_t>(json.size()));
  u32(0x4E4F534Au);
  out += json;
  u32(static_cast<uint32_t>(bin.size()));
  u32(0x004E4942u);
  out += bin;
  WriteFileAtomic(path, out);
}

void SaveObj(const Mesh& mesh, const fs::path& path) {
  const std::string stem = path.stem().string();
  std::ostringstream obj, mtl;
  obj << "# written by grop\nmtllib " << stem << ".mtl\n";
  for (size_t k = 0; k < mesh.materials.size(); ++k) {
    const Material& m = mesh.materials[k];
    mtl << "newmtl material_" << k << "\nKd " << Num(m.factor[0]) << " " << Num(m.factor[1]) << " "
        << Num(m.factor[2]) << "\nKa 0 0 0\nKs 0 0 0\nillum 1\n";
    if (!m.texture.empty()) {
      const std::string tex = stem + "_" + std::to_string(k) + ".png";
      WriteFileAtomic(path.parent_path() / tex, PngBytes(m.texture));
      mtl << "map_Kd " << tex << "\n";
    }
  }
  size_t base = 1, vt_base = 1, vn_base = 1;
  for (size_t k = 0; k < mesh.primitives.size(); ++k) {
    const Primitive& p = mesh.primitives[k];
    const size_t n = p.VertexCount();
    obj << "o part_" << k << "\nusemtl material_" << p.material << "\n";
    for (size_t v = 0; v < n; ++v) {
      obj << "v " << Num(p.positions[3 * v]) << " " << Num(p.positions[3 * v + 1]) << " "
          << Num(p.positions[3 * v + 2]);
      if (!p.colors.empty())
        obj << " " << Num(p.colors[4 * v]) << " " << Num(p.colors[4 * v + 1]) << " "
            << Num(p.colors[4 * v + 2]);
      obj << "\n";
    }
    for (size_t v = 0; !p.uvs.empty() && v < n; ++v)
      obj << "vt " << Num(p.uvs[2 * v]) << " " << Num(p.uvs[2 * v + 1]) << "\n";
    for (size_t v = 0; !p.normals.empty() && v < n; ++v)
      obj << "vn " << Num(p.normals[3 * v]) << " " << Num(p.normals[3 * v + 1]) << " "
          << Num(p.normals[3 * v + 2]) << "\n";
    const bool t = !p.uvs.empty(), nn = !p.normals.empty();
    for (size_t f = 0; f < p.indices.size(); f += 3) {
      obj << "f";
      for (int c = 0; c < 3; ++c) {
        const size_t i = p.indices[f + c];
        obj << " " << base + i;
        if (t || nn) obj << "/" << (t ? std::to_string(vt_base + i) : "");
        if (nn) obj << "/" << vn_base + i;
      }
      obj << "\n";
    }
    base += n;
    if (t) vt_base += n;
    if (nn) vn_base += n;
  }
  WriteFileAtomic(path.parent_path() / (stem + ".mtl"), mtl.str());
  WriteFileAtomic(path, obj.str());
}

}  // namespace

void SaveMesh(const Mesh& mesh, const fs::path& path) {
  mesh.Check();
  const std::string e = Lower(path.extension().string());
  if (e == ".glb") return SaveGlb(mesh, path);
  if (e == ".obj") return SaveObj(mesh, path);
  throw UsageError(path.string() + ": can only write .glb or .obj meshes");
}

}  // namespace grop::render
