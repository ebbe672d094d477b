// Reading meshes through Assimp 5.2 and writing them as GLB or OBJ + MTL + PNG.
//
// Read: OBJ (+ MTL, image textures), PLY (vertex colours or a texture; BOP models in millimetres),
// glTF 2 / GLB (embedded or external textures), COLLADA (.dae). Node transforms are baked into the
// vertices; quads and polygons are triangulated; points and lines are dropped; missing normals are
// made smooth (Assimp's GenSmoothNormals).
// Materials: the base colour texture is glTF's BASE_COLOR (Assimp 5.2 also registers it as
// DIFFUSE, so it is asked first), else DIFFUSE (OBJ map_Kd, PLY TextureFile); its factor is glTF's
// base colour factor, or 1 for other textured formats; untextured materials use the diffuse colour
// (Kd). Embedded textures ("*N" in GLB) are decoded from memory, files relative to the mesh's
// folder, both with OpenCV (PNG, JPEG, ...). UVs come out in OpenGL's convention (mesh.h).
//
// Errors: one line naming the file, as grop::FormatError ("PATH: what"): a corrupt or unreadable
// file (Assimp's message), Draco-compressed glTF (KHR_draco_mesh_compression) or KTX2 / Basis
// textures (KHR_texture_basisu), which Debian's Assimp cannot decode, and a file with no
// triangles. A texture that is missing or cannot be decoded is a warning, not an error: that
// material is rendered with its colour.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "renderers/mesh.h"

struct aiScene;  // <assimp/scene.h>

namespace grop::render {

struct MeshLoadOptions {
  // Objaverse-style: scale the largest bounding-box side to 1 and centre the box at the origin
  // (UnitCubeNormalization); otherwise the mesh keeps its own units.
  bool normalize = false;
  // Called with each warning ("PATH: texture 'x.png' not found; using the material colour").
  // Default: printed on stderr as "grop: warning: ...".
  std::function<void(const std::string&)> warn;
};

struct LoadedMesh {
  Mesh mesh;                    // normalised when asked
  Normalization normalization;  // identity unless normalised: object point = scale * (p - center)
  std::vector<std::string> warnings;
};

LoadedMesh LoadMesh(const std::filesystem::path& path, const MeshLoadOptions& options = {});

// What LoadMesh does with Assimp's scene once it is imported and post-processed (triangulated,
// transforms baked in): materials and their textures (`path` locates external ones and names
// the mesh in errors), the triangle primitives, the checks, the normalisation. Exposed so that
// tests/fuzz/fuzz_mesh.cc can run it on scenes built from fuzz bytes. Throws FormatError.
LoadedMesh MeshFromScene(const aiScene& scene, const std::filesystem::path& path,
                         const MeshLoadOptions& options = {});

// True for the extensions LoadMesh reads, case-insensitive: .obj .ply .glb .gltf .dae.
bool IsMeshFile(const std::filesystem::path& path);

// Writes `mesh` by the extension of `path`:
// - .glb: one binary glTF 2 file, textures embedded as PNG, base colour factor and texture in
//   pbrMetallicRoughness (metallic 0, roughness 1), vertex colours as COLOR_0;
// - .obj: PATH.obj, PATH.mtl (newmtl, Kd, map_Kd) and one PNG per textured material beside it,
//   named after the OBJ's stem; vertex colours as the common "v x y z r g b" extension.
// Output is deterministic (same mesh, same bytes). Throws IoError naming the file.
void SaveMesh(const Mesh& mesh, const std::filesystem::path& path);

}  // namespace grop::render
