#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/error.h"
#include "grop/files.h"
#include "render_test_util.h"
#include "renderers/mesh_io.h"
#include "renderers/procedural.h"
#include "test_util.h"

namespace grop::render {
namespace {

using grop::testing::TempDir;
using grop::testing::WriteText;
using testing::FrontView;

cv::Vec4b At(const RenderOutput& o, double u, double v) {
  return o.color.at<cv::Vec4b>(static_cast<int>(v), static_cast<int>(u));
}

// Quadrant colours land where the texture has them: catches flipped V, flipped rows and swapped
// red/blue. The quad spans u, v in [30.2, 96.8] (FrontView); sample 16 px from the centre.
void ExpectQuadrants(const RenderOutput& o, const cv::Vec4b& white = {255, 255, 255, 255}) {
  EXPECT_EQ(At(o, 47.5, 47.5), cv::Vec4b(255, 0, 0, 255)) << "top-left should be red";
  EXPECT_EQ(At(o, 79.5, 47.5), cv::Vec4b(0, 255, 0, 255)) << "top-right should be green";
  EXPECT_EQ(At(o, 47.5, 79.5), cv::Vec4b(0, 0, 255, 255)) << "bottom-left should be blue";
  EXPECT_EQ(At(o, 79.5, 79.5), white) << "bottom-right should be white";
  EXPECT_EQ(At(o, 5, 5)[3], 0);
}

TEST(MeshIo, VertexColouredPly) {
  TempDir tmp;
  // Corners (-1,-1) red, (1,-1) green, (1,1) white, (-1,1) blue; two triangles.
  WriteText(tmp / "quad.ply",
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
            "-1 -1 0 255 0 0\n1 -1 0 0 255 0\n1 1 0 255 255 255\n-1 1 0 0 0 255\n"
            "3 0 1 2\n3 0 2 3\n");
  const LoadedMesh m = LoadMesh(tmp / "quad.ply");
  ASSERT_EQ(m.mesh.TriangleCount(), 2u);
  auto r = CreateRenderer();
  const RenderOutput o = r->Render(FrontView(r->Add(m.mesh)));
  // Near each corner the corner's colour dominates.
  const cv::Vec4b tl = At(o, 33, 33), tr = At(o, 94, 33), bl = At(o, 33, 94), br = At(o, 94, 94);
  EXPECT_GT(tl[0], 200);
  EXPECT_LT(tl[2], 60);
  EXPECT_GT(tr[1], 200);
  EXPECT_LT(tr[0], 60);
  EXPECT_GT(bl[2], 200);
  EXPECT_LT(bl[0], 60);
  EXPECT_GT(br[0], 200);
  EXPECT_GT(br[1], 200);
  EXPECT_GT(br[2], 200);
}

void WriteQuadObj(const TempDir& tmp, const std::string& texture_line, bool write_png) {
  WriteText(tmp / "quad.obj",
            "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
            "vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\nvn 0 0 -1\nusemtl m\n"
            "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n");
  WriteText(tmp / "quad.mtl", "newmtl m\nKd 0.2 0.4 0.6\n" + texture_line);
  if (write_png) {
    cv::Mat bgra;
    cv::cvtColor(testing::QuadrantTexture(), bgra, cv::COLOR_RGBA2BGRA);
    cv::imwrite((tmp / "tex.png").string(), bgra);
  }
}

TEST(MeshIo, TexturedObjQuad) {
  TempDir tmp;
  WriteQuadObj(tmp, "map_Kd tex.png\n", true);
  const LoadedMesh m = LoadMesh(tmp / "quad.obj");
  EXPECT_TRUE(m.warnings.empty());
  auto r = CreateRenderer(Backend::kOsMesa, {.msaa_samples = 1, .max_size = 8192});
  ExpectQuadrants(r->Render(FrontView(r->Add(m.mesh))));
}

TEST(MeshIo, GlbRoundTripWithEmbeddedTextureAndFactor) {
  TempDir tmp;
  Mesh quad = testing::TexturedQuad(testing::QuadrantTexture());
  SaveMesh(quad, tmp / "quad.glb");
  auto r = CreateRenderer();
  ExpectQuadrants(r->Render(FrontView(r->Add(LoadMesh(tmp / "quad.glb").mesh))));
  // The base colour factor multiplies the texture.
  quad.materials[0].factor = Vec4f(1, 0.5f, 1, 1);
  SaveMesh(quad, tmp / "half.glb");
  const RenderOutput o = r->Render(FrontView(r->Add(LoadMesh(tmp / "half.glb").mesh)));
  EXPECT_NEAR(At(o, 79.5, 79.5)[1], 128, 1);
  EXPECT_EQ(At(o, 79.5, 79.5)[0], 255);
}

TEST(MeshIo, ProceduralObjectSurvivesGlbAndObj) {
  TempDir tmp;
  const Mesh mesh = MakeProceduralObject(Split::kTest, 3, {.texture_size = 64});
  SaveMesh(mesh, tmp / "obj.glb");
  SaveMesh(mesh, tmp / "o.obj");
  EXPECT_TRUE(std::filesystem::exists(tmp / "o.mtl"));
  EXPECT_TRUE(std::filesystem::exists(tmp / "o_0.png"));
  auto r = CreateRenderer();
  RenderRequest rq = FrontView(r->Add(mesh));
  rq.R = RotX(0.9) * RotZ(0.4);
  const RenderOutput ref = r->Render(rq);
  for (const char* f : {"obj.glb", "o.obj"}) {
    SCOPED_TRACE(f);
    const LoadedMesh m = LoadMesh(tmp / f);
    EXPECT_TRUE(m.warnings.empty());
    EXPECT_EQ(m.mesh.TriangleCount(), mesh.TriangleCount());
    rq.mesh = r->Add(m.mesh);
    const RenderOutput o = r->Render(rq);
    EXPECT_LE(cv::norm(o.mask, ref.mask, cv::NORM_L1) / 255, 3);
    cv::Mat diff;
    cv::absdiff(o.color, ref.color, diff);
    EXPECT_LT(cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2], 3.0);
  }
  // Saving is deterministic.
  SaveMesh(mesh, tmp / "again.glb");
  EXPECT_EQ(ReadFile(tmp / "obj.glb"), ReadFile(tmp / "again.glb"));
}

TEST(MeshIo, NormalizationMakesUnitBox) {
  TempDir tmp;
  WriteQuadObj(tmp, "", false);
  const LoadedMesh m = LoadMesh(tmp / "quad.obj", {.normalize = true, .warn = nullptr});
  Vec3f lo, hi;
  m.mesh.Bounds(&lo, &hi);
  EXPECT_NEAR((hi - lo).maxCoeff(), 1.0, 1e-6);
  EXPECT_NEAR(m.normalization.scale, 0.5, 1e-9);
  EXPECT_NEAR((lo + hi).norm(), 0.0, 1e-6);
}

// Each bad input fails in one line that names the file, or warns.
void ExpectError(const std::filesystem::path& p, const std::string& part) {
  try {
    LoadMesh(p);
    ADD_FAILURE() << p << " loaded";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(p.string()), std::string::npos) << what;
    EXPECT_NE(what.find(part), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

std::string Glb(const std::string& json) {
  std::string j = json;
  while (j.size() % 4) j.push_back(' ');
  std::string out = "glTF";
  auto u32 = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2);
  u32(static_cast<uint32_t>(20 + j.size()));
  u32(static_cast<uint32_t>(j.size()));
  u32(0x4E4F534Au);
  return out + j;
}

TEST(MeshIo, BadInputs) {
  TempDir tmp;
  ExpectError(tmp / "absent.obj", "no such mesh file");
  WriteText(tmp / "notes.txt", "hello");
  ExpectError(tmp / "notes.txt", "not a mesh file");
  WriteText(tmp / "corrupt.ply", "ply\nformat ascii 1.0\nelement vertex 3\nthis is not a ply\n");
  ExpectError(tmp / "corrupt.ply", "corrupt PLY");
  WriteText(tmp / "garbage.glb", std::string("glTF\x02\0\0\0garbage", 15));
  ExpectError(tmp / "garbage.glb", "cannot read mesh");
  WriteText(tmp / "points.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  ExpectError(tmp / "points.ply", "no triangles");
  const std::string draco =
      R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],)"
      R"("extensionsRequired":["KHR_draco_mesh_compression"],"meshes":[]})";
  WriteText(tmp / "draco.glb", Glb(draco));
  ExpectError(tmp / "draco.glb", "Draco");
  WriteText(tmp / "draco.gltf", draco);
  ExpectError(tmp / "draco.gltf", "Draco");
  WriteText(tmp / "ktx2.gltf",
            R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_texture_basisu"],)"
            R"("images":[{"uri":"a.ktx2","mimeType":"image/ktx2"}]})");
  ExpectError(tmp / "ktx2.gltf", "KTX2");
}

// An OBJ whose face list mixes a two-index face ("f 1 2", a line) and a face with a repeated
// index among its triangles, as 22 of Debian's sweethome3d-furniture models do: Assimp's OBJ
// importer leaves the line in the polygon mesh unflagged, which its validation refused ("is a
// LINE but aiMesh::mPrimitiveTypes does not report the LINE flag"). The loader drops the
// faces without area and keeps every triangle, including one far smaller than 1e-6 square units
// (the degenerate-face step's area test is off), and the quad still renders in full.
TEST(MeshIo, ObjLineAndRepeatedIndexFacesAreDroppedAndTrianglesKept) {
  TempDir tmp;
  WriteText(tmp / "mixed.obj",
            "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
            "v 5 5 0\nv 5.0001 5 0\nv 5 5.0001 0\n"
            "f 1 2 3\nf 1 2\nf 1 3 4\nf 2 2 3\nf 5 6 7\n");
  const LoadedMesh m = LoadMesh(tmp / "mixed.obj");
  size_t triangles = 0;
  for (const Primitive& p : m.mesh.primitives) triangles += p.TriangleCount();
  EXPECT_EQ(triangles, 3u);  // the quad's two and the tiny one (area 5e-9)
  // A file of such lines alone has no triangles left: the usual error.
  WriteText(tmp / "lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf 2 3\n");
  ExpectError(tmp / "lines.obj", "no triangles");
  // A line beside a face indexing a vertex that does not exist is an error, never a read of it.
  WriteText(tmp / "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\nf 1 2 9\n");
  ExpectError(tmp / "bad.obj", "out of range");
}

TEST(MeshIo, MissingTextureWarnsAndUsesMaterialColour) {
  TempDir tmp;
  WriteQuadObj(tmp, "map_Kd missing.png\n", false);
  std::vector<std::string> seen;
  const LoadedMesh m =
      LoadMesh(tmp / "quad.obj",
               {.normalize = false, .warn = [&](const std::string& w) { seen.push_back(w); }});
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NE(seen[0].find("missing.png"), std::string::npos);
  EXPECT_NE(seen[0].find((tmp / "quad.obj").string()), std::string::npos);
  auto r = CreateRenderer();
  const RenderOutput o = r->Render(FrontView(r->Add(m.mesh)));
  const cv::Vec4b c = At(o, 63.5, 63.5);  // Kd 0.2 0.4 0.6
  EXPECT_NEAR(c[0], 51, 1);
  EXPECT_NEAR(c[1], 102, 1);
  EXPECT_NEAR(c[2], 153, 1);
}

// COLLADA (issue 3): a quad at z = 0 spanning [-1, 1]^2 with a red Lambert material, written
// here. FrontView projects it to u, v in [30.17, 96.83], so exactly the 66 x 66 pixel
// centres 31..96 are covered; the top-left triangle is red and the bottom-right one green, which
// catches a flipped or rotated up axis (Y_UP: no rotation).
TEST(MeshIo, ColladaQuadRendersItsMask) {
  TempDir tmp;
  auto effect = [](const std::string& id, const std::string& rgba) {
    return "<effect id=\"" + id +
           "\"><profile_COMMON><technique sid=\"common\"><lambert><diffuse>" + "<color>" + rgba +
           "</color></diffuse></lambert></technique></profile_COMMON></effect>";
  };
  WriteText(
      tmp / "quad.dae",
      "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
      "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
      "<asset><unit name=\"meter\" meter=\"1\"/><up_axis>Y_UP</up_axis></asset>\n"
      "<library_effects>" +
          effect("red-fx", "1 0 0 1") + effect("green-fx", "0 1 0 1") +
          "</library_effects>\n"
          "<library_materials><material id=\"red\"><instance_effect url=\"#red-fx\"/></material>"
          "<material id=\"green\"><instance_effect url=\"#green-fx\"/></material>"
          "</library_materials>\n"
          "<library_geometries><geometry id=\"quad\"><mesh>\n"
          "<source id=\"pos\"><float_array id=\"pos-array\" count=\"12\">"
          "-1 -1 0 1 -1 0 1 1 0 -1 1 0</float_array><technique_common>"
          "<accessor source=\"#pos-array\" count=\"4\" stride=\"3\"><param name=\"X\" "
          "type=\"float\"/><param name=\"Y\" type=\"float\"/><param name=\"Z\" "
          "type=\"float\"/></accessor></technique_common></source>\n"
          "<vertices id=\"vtx\"><input semantic=\"POSITION\" source=\"#pos\"/></vertices>\n"
          "<triangles material=\"m0\" count=\"1\"><input semantic=\"VERTEX\" source=\"#vtx\" "
          "offset=\"0\"/><p>0 1 3</p></triangles>\n"
          "<triangles material=\"m1\" count=\"1\"><input semantic=\"VERTEX\" source=\"#vtx\" "
          "offset=\"0\"/><p>1 2 3</p></triangles>\n"
          "</mesh></geometry></library_geometries>\n"
          "<library_visual_scenes><visual_scene id=\"scene\"><node id=\"n\">"
          "<instance_geometry url=\"#quad\"><bind_material><technique_common>"
          "<instance_material symbol=\"m0\" target=\"#red\"/>"
          "<instance_material symbol=\"m1\" target=\"#green\"/>"
          "</technique_common></bind_material></instance_geometry></node></visual_scene>"
          "</library_visual_scenes>\n"
          "<scene><instance_visual_scene url=\"#scene\"/></scene>\n</COLLADA>\n");
  const LoadedMesh m = LoadMesh(tmp / "quad.dae");
  EXPECT_TRUE(m.warnings.empty());
  ASSERT_EQ(m.mesh.TriangleCount(), 2u);
  auto r = CreateRenderer();
  const RenderOutput o = r->Render(FrontView(r->Add(m.mesh)));
  EXPECT_EQ(cv::countNonZero(o.mask), 66 * 66);
  EXPECT_EQ(cv::countNonZero(o.mask(cv::Rect(31, 31, 66, 66))), 66 * 66);
  // Object (-1, -1) (vertex 0, in the red triangle) is the image's top-left (FrontView).
  EXPECT_EQ(At(o, 40, 40), cv::Vec4b(255, 0, 0, 255));
  EXPECT_EQ(At(o, 88, 88), cv::Vec4b(0, 255, 0, 255));
  EXPECT_EQ(At(o, 5, 5)[3], 0);
}

TEST(MeshIo, IsMeshFile) {
  EXPECT_TRUE(IsMeshFile("a/b.OBJ"));
  EXPECT_TRUE(IsMeshFile("x.glb"));
  EXPECT_TRUE(IsMeshFile("x.gltf"));
  EXPECT_TRUE(IsMeshFile("x.dae"));
  EXPECT_TRUE(IsMeshFile("x.ply"));
  EXPECT_FALSE(IsMeshFile("x.png"));
  EXPECT_FALSE(IsMeshFile("x.mtl"));
}

// A real BOP mesh at a pose from LM-O: the rendered mask's box matches the dataset's bbox_obj.
TEST(MeshIo, LmoDuckMatchesSceneGtInfoBoxes) {
  const auto data = grop::testing::SharedDataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data absent: skipping the LM-O duck test";
  const auto root = data / "lmo-mini";
  const auto scene = root / "test" / "000002";
  const auto gt = nlohmann::json::parse(ReadFile(scene / "scene_gt.json"));
  const auto info = nlohmann::json::parse(ReadFile(scene / "scene_gt_info.json"));
  const auto cam = nlohmann::json::parse(ReadFile(scene / "scene_camera.json"));
  const LoadedMesh duck = LoadMesh(root / "models" / "obj_000009.ply");
  EXPECT_EQ(duck.mesh.TriangleCount(), 15820u);
  auto r = CreateRenderer();
  const MeshId id = r->Add(duck.mesh);
  int checked = 0;
  for (const auto& [im, objs] : gt.items()) {
    for (size_t k = 0; k < objs.size(); ++k) {
      if (objs[k]["obj_id"] != 9) continue;
      const auto box = info[im][k]["bbox_obj"].get<std::vector<double>>();
      if (box[2] <= 0) continue;
      RenderRequest rq;
      rq.mesh = id;
      rq.width = 640;
      rq.height = 480;
      rq.K = Mat3FromRowMajor(cam[im]["cam_K"].get<std::vector<double>>().data());
      rq.R =
          NearestRotation(Mat3FromRowMajor(objs[k]["cam_R_m2c"].get<std::vector<double>>().data()));
      const auto t = objs[k]["cam_t_m2c"].get<std::vector<double>>();
      rq.t = Vec3(t[0], t[1], t[2]);
      const RenderOutput o = r->Render(rq);
      // The box as BOP's calc_2d_bbox writes it: [xmin, ymin, xmax - xmin, ymax - ymin]. (Our
      // boxes come out 1 px right of and below LM-O's bbox_obj on every edge: BOP's renderer
      // samples pixels off OpenCV's integer centres, which the cube test pins down for ours.)
      const cv::Rect b = cv::boundingRect(o.mask);
      const cv::Rect2d g(box[0], box[1], box[2], box[3]), mine(b.x, b.y, b.width - 1, b.height - 1);
      const double iou = (g & mine).area() / (g | mine).area();
      EXPECT_GE(iou, 0.9) << "image " << im << ": rendered " << mine << " vs bbox_obj " << g;
      // Depth is in millimetres, around the translation's z.
      double lo, hi;
      cv::minMaxLoc(o.depth, &lo, &hi, nullptr, nullptr, o.mask);
      EXPECT_NEAR(0.5 * (lo + hi), t[2], 60.0) << "image " << im;
      ++checked;
    }
  }
  EXPECT_GT(checked, 5);
}

}  // namespace
}  // namespace grop::render
