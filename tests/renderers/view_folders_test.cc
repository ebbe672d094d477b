#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grop/files.h"
#include "grop/random.h"
#include "grop/sha256.h"
#include "render_test_util.h"
#include "renderers/background.h"
#include "renderers/mesh_io.h"
#include "renderers/procedural.h"
#include "renderers/view_folders.h"
#include "test_util.h"

namespace grop::render {
namespace {

namespace fs = std::filesystem;
using grop::testing::ReadTree;
using grop::testing::TempDir;

RenderJob SmallJob(const fs::path& out, int threads) {
  RenderJob job;
  job.objects = ProceduralObjects(Split::kTest, 3);
  job.out_dir = out;
  job.views = 3;
  job.size = 64;
  job.threads = threads;
  job.procedural.texture_size = 64;
  return job;
}

TEST(ViewFolders, ByteIdenticalAcrossRunsAndThreadCounts) {
  TempDir a, b, c;
  std::vector<RenderProgress> seen;
  RenderJob job = SmallJob(a.path(), 1);
  job.progress = [&](const RenderProgress& p) { seen.push_back(p); };
  const RenderSummary s = RenderViewFolders(job);
  EXPECT_EQ(s.objects, 3);
  EXPECT_EQ(s.views, 9);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back().objects_done, 3);
  EXPECT_EQ(seen.back().views_done, 9);
  RenderViewFolders(SmallJob(b.path(), 2));
  RenderViewFolders(SmallJob(c.path(), 3));
  const auto fa = ReadTree(a.path());
  EXPECT_EQ(fa.size(), 3u * (3 * 3 + 1));
  EXPECT_EQ(fa, ReadTree(b.path()));
  EXPECT_EQ(fa, ReadTree(c.path()));
}

// views.json alone is enough to check a render: project the mesh with normalization, K, R, t.
TEST(ViewFolders, ViewsJsonDescribesTheRender) {
  TempDir tmp;
  const fs::path meshes = tmp / "meshes";
  fs::create_directories(meshes / "duckish");
  // A mesh file in its own folder, in units far from 1 and off-centre: normalisation matters.
  Mesh m = MakeProceduralObject(Split::kTrain, 7, {.texture_size = 32});
  m.Transform(250.0, Eigen::Vector3d(-0.3, 0.1, 0.2));
  SaveMesh(m, meshes / "duckish" / "model.glb");
  RenderJob job;
  job.objects = MeshObjects(meshes);
  ASSERT_EQ(job.objects.size(), 1u);
  EXPECT_EQ(job.objects[0].name, "duckish");
  job.out_dir = tmp / "out";
  job.views = 4;
  job.size = 96;
  RenderViewFolders(job);

  const fs::path dir = tmp / "out" / "duckish";
  const auto doc = nlohmann::json::parse(ReadFile(dir / "views.json"));
  EXPECT_EQ(doc["format"], "grop-views");
  const double scale = doc["normalization"]["scale"];
  const auto center = doc["normalization"]["center"].get<std::vector<double>>();
  EXPECT_NEAR(scale, 1.0 / 250.0, 1e-6);
  const double depth_scale = doc["depth"]["depth_scale"];
  const Mesh src = LoadMesh(doc["source"]["path"].get<std::string>()).mesh;
  ASSERT_EQ(doc["views"].size(), 4u);
  for (const auto& v : doc["views"]) {
    const Mat3 K = Mat3FromRowMajor(v["K"].get<std::vector<double>>().data());
    const Mat3 R = Mat3FromRowMajor(v["R"].get<std::vector<double>>().data());
    const auto tv = v["t"].get<std::vector<double>>();
    const Vec3 t(tv[0], tv[1], tv[2]);
    EXPECT_NEAR(K(0, 0), 560.0 * 96 / 512, 1e-9);
    EXPECT_NEAR(K(0, 2), 47.5, 1e-9);
    EXPECT_NEAR(t.norm(), 1.85, 0.36);  // distance U(1.5, 2.2) to the centred object
    double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9, zmin = 1e9;
    for (const auto& p : src.primitives)
      for (size_t i = 0; i < p.positions.size(); i += 3) {
        const Vec3 mp(p.positions[i], p.positions[i + 1], p.positions[i + 2]);
        const Vec3 x = R * (scale * (mp - Vec3(center[0], center[1], center[2]))) + t;
        const Vec3 uv = K * x / x.z();
        umin = std::min(umin, uv.x()), umax = std::max(umax, uv.x());
        vmin = std::min(vmin, uv.y()), vmax = std::max(vmax, uv.y());
        zmin = std::min(zmin, x.z());
      }
    const cv::Mat mask =
        cv::imread((dir / v["mask"].get<std::string>()).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat depth =
        cv::imread((dir / v["depth"].get<std::string>()).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat rgba =
        cv::imread((dir / v["image"].get<std::string>()).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(mask.type(), CV_8U);
    ASSERT_EQ(depth.type(), CV_16U);
    ASSERT_EQ(rgba.type(), CV_8UC4);
    const cv::Rect b = cv::boundingRect(mask);
    // Pixel centres covered vs vertex extremes: a thin spike may reach past the last centre.
    EXPECT_NEAR(b.x, umin, 1.5);
    EXPECT_NEAR(b.x + b.width - 1, umax, 1.5);
    EXPECT_NEAR(b.y, vmin, 1.5);
    EXPECT_NEAR(b.y + b.height - 1, vmax, 1.5);
    double dmin, dmax;
    cv::minMaxLoc(depth, &dmin, &dmax, nullptr, nullptr, mask);
    EXPECT_NEAR(dmin * depth_scale, zmin, 0.02);
    EXPECT_EQ(cv::countNonZero(mask), cv::countNonZero(depth));
  }
}

TEST(ViewFolders, GivenPosesAndBackgrounds) {
  TempDir tmp;
  SaveMesh(testing::UnitCube(), tmp / "in" / "m" / "cube.glb");
  RenderJob job;
  job.objects = MeshObjects(tmp / "in");
  EXPECT_EQ(job.objects[0].name, "m");  // the only mesh of its folder: the folder's name
  GivenView v;
  v.K << 300, 0, 150, 0, 320, 100, 0, 0, 1;
  v.R = RotX(0.3);
  v.t = Vec3(0.1, 0, 4);
  v.width = 320;
  v.height = 200;
  job.objects[0].poses = {v, v};
  job.normalize = false;
  job.out_dir = tmp / "out";
  job.background = BackgroundOptions::Parse("color:10,20,30");
  RenderViewFolders(job);
  const auto doc = nlohmann::json::parse(ReadFile(tmp / "out" / "m" / "views.json"));
  EXPECT_EQ(doc["camera"]["name"], "given-poses");
  EXPECT_EQ(doc["width"], 320);
  EXPECT_EQ(doc["normalization"]["scale"], 1.0);
  EXPECT_EQ(doc["views"][0]["K"][4], 320.0);
  const cv::Mat img = cv::imread((tmp / "out" / "m" / "000.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(img.at<cv::Vec4b>(0, 0), cv::Vec4b(30, 20, 10, 255));  // BGRA on disk
  EXPECT_THROW(BackgroundOptions::Parse("color:1,2"), std::exception);
  EXPECT_THROW(BackgroundOptions::Parse("sky"), std::exception);
}

TEST(ViewFolders, MeshObjectNamesAndBadMeshes) {
  TempDir tmp;
  SaveMesh(testing::UnitCube(), tmp / "a" / "x.glb");
  SaveMesh(testing::UnitCube(), tmp / "b" / "x.glb");
  SaveMesh(testing::UnitCube(), tmp / "b" / "y.obj");
  grop::testing::WriteText(tmp / "broken.ply", "ply\ngarbage\n");
  const auto objs = MeshObjects(tmp.path());
  std::vector<std::string> names;
  for (const auto& o : objs) names.push_back(o.name);
  EXPECT_EQ(names, (std::vector<std::string>{"a", "x", "y", "broken"}));
  RenderJob job;
  job.objects = objs;
  job.out_dir = tmp / "out";
  job.views = 1;
  job.size = 32;
  EXPECT_THROW(RenderViewFolders(job), std::exception);
  job.stop_on_error = false;
  const RenderSummary s = RenderViewFolders(job);
  EXPECT_EQ(s.objects, 3);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_NE(s.failures[0].find("broken.ply"), std::string::npos);
}

TEST(Procedural, SeededDisjointAndNonSymmetric) {
  EXPECT_EQ(ProceduralSeed(Split::kTrain, 5) % 2, 0u);
  EXPECT_EQ(ProceduralSeed(Split::kTest, 5) % 2, 1u);
  EXPECT_EQ(ProceduralName(Split::kTest, 12), "test-000012");
  const ProceduralOptions small{.texture_size = 32};
  const Mesh a = MakeProceduralObject(Split::kTest, 1, small);
  const Mesh b = MakeProceduralObject(Split::kTest, 1, small);
  const Mesh c = MakeProceduralObject(Split::kTrain, 1, small);
  EXPECT_EQ(a.primitives[0].positions, b.primitives[0].positions);
  EXPECT_EQ(cv::norm(a.materials[0].texture, b.materials[0].texture, cv::NORM_INF), 0);
  EXPECT_FALSE(a.primitives.size() == c.primitives.size() &&
               a.primitives[0].positions == c.primitives[0].positions);
  // Non-symmetric: renders under a few rotations of the object differ from the original.
  auto r = CreateRenderer();
  for (int64_t i = 0; i < 4; ++i) {
    const MeshId id = r->Add(MakeProceduralObject(Split::kTest, i, small));
    RenderRequest rq = testing::FrontView(id);
    rq.R = RotX(0.4);
    const RenderOutput ref = r->Render(rq);
    for (const Mat3& s : {RotZ(3.14159265358979), RotX(3.14159265358979), RotY(3.14159265358979)}) {
      rq.R = RotX(0.4) * s;
      const RenderOutput o = r->Render(rq);
      EXPECT_GT(cv::norm(o.mask, ref.mask, cv::NORM_L1) / 255 +
                    cv::norm(o.color, ref.color, cv::NORM_L1) / 1000,
                50);
    }
  }
}

// SHA-256 of everything a render reads from `mesh`: each primitive's attribute arrays and
// indices, then each material's factor and texture bytes.
std::string MeshDigest(const Mesh& mesh) {
  std::string bytes;
  auto add = [&](const auto& v) {
    bytes.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0]));
  };
  for (const Primitive& p : mesh.primitives) {
    for (const auto* v : {&p.positions, &p.normals, &p.uvs, &p.colors}) add(*v);
    add(p.indices);
  }
  for (const Material& m : mesh.materials) {
    add(std::vector<float>(m.factor.data(), m.factor.data() + 4));
    const cv::Mat t = m.texture.isContinuous() ? m.texture : m.texture.clone();
    bytes.append(reinterpret_cast<const char*>(t.data), t.total() * t.elemSize());
  }
  return Sha256Hex(bytes);
}

// The procedural objects and the noise background are the synthetic benchmark's data: the
// published lists' views were rendered from them. Their digests are the ones those renders were
// made with (GCC 12); a change of the generators, of the order of their draws or of the
// compiler's argument order (grop/random.h, "Order of draws") changes them, and with them every
// render. CI runs this program built by clang as well (scripts/fuzz.sh), which evaluates a call's
// arguments in the other order. A deliberate change of the generators must republish the lists.
TEST(Procedural, ObjectsAreTheOnesThePublishedViewsWereRenderedFrom) {
  EXPECT_EQ(MeshDigest(MakeProceduralObject(Split::kTest, 0)),
            "bd83672968a3b81180c8caa230b423985f43a6e10c1c19fb819fd078963ac354");
  EXPECT_EQ(MeshDigest(MakeProceduralObject(Split::kTest, 7)),
            "247c52c3ba2c5c1c20d555ed4f95f7b4c62b16e1359d4b5dffefb0b40b2c3f37");
  EXPECT_EQ(MeshDigest(MakeProceduralObject(Split::kTrain, 3)),
            "a20c4dcb95a1744a20f36b27418f91a55432216f7511a27be7695e7c89d9775e");
}

TEST(Background, NoiseIsTheOneThePublishedViewsWereRenderedOver) {
  const cv::Mat rgba(48, 64, CV_8UC4, cv::Scalar(200, 100, 50, 0));
  Rng rng(11, "background/test");
  const cv::Mat out = ApplyBackground(rgba, BackgroundOptions::Parse("noise"), {}, rng);
  ASSERT_TRUE(out.isContinuous());
  EXPECT_EQ(Sha256Hex({reinterpret_cast<const char*>(out.data), out.total() * out.elemSize()}),
            "07428fea3a32c7e7a0119b93d3879f314ec0524a0d4dce0528891c0d648ca1ad");
}

}  // namespace
}  // namespace grop::render
