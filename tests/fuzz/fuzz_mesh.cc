// Fuzzes what GROP does with a mesh after Assimp imported it (renderers/mesh_io.h: MeshFromScene,
// the second half of LoadMesh): materials and textures, triangle primitives, the renderability
// checks and the Objaverse normalisation (UnitCubeNormalization). Assimp itself is not fuzzed:
// the input builds an aiScene of the shapes Assimp's post-processing hands over (meshes of
// triangles, points or lines, any float, vertex attributes or not, materials with colours and
// embedded or external textures; indices are not trusted, as MeshFromScene does not trust them).
//
// What loads must be renderable (Mesh::Check passes) and, normalised, have finite positions
// inside the unit cube with the largest side 1 (or a single point at the origin).
#include <assimp/material.h>
#include <assimp/scene.h>
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "fuzz_util.h"
#include "grop/files.h"
#include "renderers/mesh_io.h"

using namespace grop;
using namespace grop::render;
namespace fs = std::filesystem;

namespace {

// The mesh's folder in the temporary one, with one real texture in it ("tex.png").
const fs::path& MeshPath() {
  static const fs::path p = [] {
    const fs::path dir = fuzz::TempDir();
    cv::imwrite((dir / "tex.png").string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(10, 200, 30)));
    return dir / "mesh.obj";
  }();
  return p;
}

// A float from 4 raw bytes: any bit pattern, NaN and infinities included, or a small integer
// (so that inputs can also make ordinary, well-formed meshes).
float Float(FuzzedDataProvider& in) {
  if (in.ConsumeBool()) return static_cast<float>(in.ConsumeIntegralInRange<int>(-4, 4));
  uint32_t bits = in.ConsumeIntegral<uint32_t>();
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

aiTexture* MakeTexture(FuzzedDataProvider& in) {
  auto* t = new aiTexture;
  if (in.ConsumeBool()) {  // raw BGRA texels
    t->mWidth = in.ConsumeIntegralInRange<unsigned>(1, 8);
    t->mHeight = in.ConsumeIntegralInRange<unsigned>(1, 8);
    t->pcData = new aiTexel[t->mWidth * t->mHeight];
    for (unsigned i = 0; i < t->mWidth * t->mHeight; ++i)
      t->pcData[i] = {in.ConsumeIntegral<uint8_t>(), in.ConsumeIntegral<uint8_t>(),
                      in.ConsumeIntegral<uint8_t>(), in.ConsumeIntegral<uint8_t>()};
  } else {  // compressed: a real PNG, a cut one, or no image at all (OpenCV is not fuzzed)
    std::vector<uchar> png;
    cv::imencode(".png", cv::Mat(3, 5, CV_8UC4, cv::Scalar(1, 2, 3, 255)), png);
    const int kind = in.ConsumeIntegralInRange<int>(0, 2);
    if (kind == 1) png.resize(png.size() / 2);
    if (kind == 2) png.assign({'n', 'o', 'p', 'e'});
    t->mWidth = static_cast<unsigned>(png.size());
    t->mHeight = 0;
    t->pcData = new aiTexel[(png.size() + sizeof(aiTexel) - 1) / sizeof(aiTexel)];
    std::memcpy(t->pcData, png.data(), png.size());
    std::strcpy(t->achFormatHint, "png");
  }
  return t;
}

aiMaterial* MakeMaterial(FuzzedDataProvider& in) {
  auto* m = new aiMaterial;
  if (in.ConsumeBool()) {
    const aiString name(in.ConsumeRandomLengthString(16));
    m->AddProperty(&name, AI_MATKEY_NAME);
  }
  if (in.ConsumeBool()) {
    const aiColor4D c(Float(in), Float(in), Float(in), Float(in));
    m->AddProperty(&c, 1, AI_MATKEY_COLOR_DIFFUSE);
  }
  if (in.ConsumeBool()) {
    const aiColor4D c(Float(in), Float(in), Float(in), Float(in));
    m->AddProperty(&c, 1, AI_MATKEY_BASE_COLOR);
  }
  if (in.ConsumeBool()) {
    static const char* const kRefs[] = {"*0",          "*1",           "*7", "tex.png",
                                        "missing.png", "sub\\tex.png", ""};
    const aiString ref(kRefs[in.ConsumeIntegralInRange<size_t>(0, std::size(kRefs) - 1)]);
    const aiTextureType type = in.ConsumeBool() ? aiTextureType_DIFFUSE : aiTextureType_BASE_COLOR;
    m->AddProperty(&ref, AI_MATKEY_TEXTURE(type, 0));
  }
  return m;
}

aiMesh* MakeMesh(FuzzedDataProvider& in) {
  auto* m = new aiMesh;
  m->mPrimitiveTypes = in.ConsumeIntegralInRange<unsigned>(0, 15);
  m->mMaterialIndex = in.ConsumeIntegralInRange<unsigned>(0, 4);
  const unsigned n = in.ConsumeIntegralInRange<unsigned>(0, 32);
  m->mNumVertices = n;
  m->mVertices = new aiVector3D[n];
  for (unsigned v = 0; v < n; ++v) m->mVertices[v] = aiVector3D(Float(in), Float(in), Float(in));
  if (in.ConsumeBool()) {
    m->mNormals = new aiVector3D[n];
    for (unsigned v = 0; v < n; ++v) m->mNormals[v] = aiVector3D(Float(in), Float(in), Float(in));
  }
  if (in.ConsumeBool()) {
    m->mTextureCoords[0] = new aiVector3D[n];
    m->mNumUVComponents[0] = 2;
    for (unsigned v = 0; v < n; ++v) m->mTextureCoords[0][v] = aiVector3D(Float(in), Float(in), 0);
  }
  if (in.ConsumeBool()) {
    m->mColors[0] = new aiColor4D[n];
    for (unsigned v = 0; v < n; ++v)
      m->mColors[0][v] = aiColor4D(Float(in), Float(in), Float(in), Float(in));
  }
  const unsigned faces = in.ConsumeIntegralInRange<unsigned>(0, 32);
  m->mNumFaces = faces;
  m->mFaces = new aiFace[faces];
  for (unsigned f = 0; f < faces; ++f) {
    aiFace& face = m->mFaces[f];
    face.mNumIndices = in.ConsumeIntegralInRange<unsigned>(1, 4);
    face.mIndices = new unsigned[face.mNumIndices];
    for (unsigned i = 0; i < face.mNumIndices; ++i)
      face.mIndices[i] = in.ConsumeBool() && n > 0 ? in.ConsumeIntegralInRange<unsigned>(0, n - 1)
                                                   : in.ConsumeIntegral<unsigned>();
  }
  return m;
}

void CheckNormalised(const LoadedMesh& out) {
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (const Primitive& p : out.mesh.primitives)
    for (size_t i = 0; i < p.positions.size(); ++i) {
      const float v = p.positions[i];
      if (!std::isfinite(v)) fuzz::Bug("a normalised position is not finite");
      lo[i % 3] = std::min(lo[i % 3], v);
      hi[i % 3] = std::max(hi[i % 3], v);
    }
  float side = 0;
  for (int c = 0; c < 3; ++c) {
    if (lo[c] < -0.5001f || hi[c] > 0.5001f)
      fuzz::Bug("a normalised mesh leaves the unit cube: [" + std::to_string(lo[c]) + ", " +
                std::to_string(hi[c]) + "]");
    side = std::max(side, hi[c] - lo[c]);
  }
  if (side != 0 && std::abs(side - 1) > 1e-3)
    fuzz::Bug("a normalised mesh's largest side is " + std::to_string(side) + ", not 1");
  if (!(out.normalization.scale > 0) || !std::isfinite(out.normalization.scale))
    fuzz::Bug("the normalisation's scale is not a positive number");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  aiScene scene;
  scene.mNumTextures = in.ConsumeIntegralInRange<unsigned>(0, 2);
  scene.mTextures = new aiTexture*[scene.mNumTextures];
  for (unsigned i = 0; i < scene.mNumTextures; ++i) scene.mTextures[i] = MakeTexture(in);
  scene.mNumMaterials = in.ConsumeIntegralInRange<unsigned>(0, 3);
  scene.mMaterials = new aiMaterial*[scene.mNumMaterials];
  for (unsigned i = 0; i < scene.mNumMaterials; ++i) scene.mMaterials[i] = MakeMaterial(in);
  scene.mNumMeshes = in.ConsumeIntegralInRange<unsigned>(0, 3);
  scene.mMeshes = new aiMesh*[scene.mNumMeshes];
  for (unsigned i = 0; i < scene.mNumMeshes; ++i) scene.mMeshes[i] = MakeMesh(in);

  for (const bool normalize : {false, true}) {
    MeshLoadOptions o;
    o.normalize = normalize;
    o.warn = [](const std::string&) {};
    fuzz::ExpectOnly(
        [&] {
          const LoadedMesh out = MeshFromScene(scene, MeshPath(), o);
          try {
            out.mesh.Check();
          } catch (const std::invalid_argument& e) {
            fuzz::Bug(std::string("a loaded mesh is not renderable: ") + e.what());
          }
          if (normalize) CheckNormalised(out);
        },
        MeshPath().string());
  }
  return 0;
}
