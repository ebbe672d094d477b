// Dataset loaders: every source of views that pair protocols draw from.
//
// A Dataset is a flat list of object views with their ground truth, each view's image given
// relative to the dataset root so that pair lists stay relocatable. Loaders check what they read
// and name the file and the field on error; they never decode images except where a box must come
// from a mask.
//
// Sources:
// - BOP (LINEMOD `lm`, `lmo`, and any dataset with the same files): camera.json,
//   models/models_info.json, SPLIT/SCENE/{scene_camera,scene_gt,scene_gt_info}.json, rgb/,
//   mask_visib/ when present. The 2D box is `bbox_visib`; visibility from `visib_fract` and
//   `px_count_visib`.
// - Zero123 view folders (`views_release/UID/NNN.png` RGBA + `NNN.npy` 3x4 world-to-camera in
//   Blender camera axes, converted to OpenCV with diag(1, -1, -1)); K from Zero123's camera:
//   35 mm lens on a 32 mm sensor, so fx = fy = 35/32 * width, principal point at the image centre.
// - Folders written by `grop render` (one folder per object with a `views.json`).
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grop/crop.h"
#include "grop/json_fields.h"
#include "grop/rotation.h"

namespace grop {

struct DatasetView {
  std::string object;  // object name ("cat" for LINEMOD id 6; the folder name otherwise)
  std::string key;     // unique within the object; used in pair ids ("000002-000047-3", "007")
  std::string image;   // relative to the dataset root
  std::string mask;    // relative path of the visibility mask, or "" (RGBA alpha is the mask)
  // Depth image relative to the root, or "" (docs/depth.md): 16-bit, camera z in millimetres =
  // value * depth_scale_mm. BOP: depth/IMID.png with scene_camera.json's depth_scale; render
  // folders: NNN_depth.png with views.json's depth.depth_scale, object units read as metres.
  std::string depth;
  double depth_scale_mm = 0;
  Mat3 K = Mat3::Identity();
  Mat3 R = Mat3::Identity();  // object-to-camera, OpenCV axes
  Vec3 t = Vec3::Zero();      // object-to-camera translation, dataset units
  int width = 0, height = 0;  // image size, pixels
  std::optional<Box> bbox;    // visible 2D box from the dataset (edge coordinates), if given
  double visib_fract = 1.0;   // fraction of the object visible (BOP), 1 when unknown
  int px_count_visib = -1;    // visible pixels (BOP), -1 when unknown
};

struct Dataset {
  std::string kind;  // "bop", "zero123", "grop-render"
  std::filesystem::path root;
  std::vector<DatasetView> views;    // grouped by object, objects in `objects` order
  std::vector<std::string> objects;  // sorted by name (BOP: by object id)
  Json info = Json::object();        // what the loader read (scenes, split), for list headers
};

// LINEMOD's object names by BOP id (PROTOCOL.md), "obj_000016" style for other ids.
std::string LinemodObjectName(int obj_id);
// The BOP id of a LINEMOD name, or -1.
int LinemodObjectId(const std::string& name);

struct BopLoadOptions {
  std::filesystem::path root;
  std::string split = "test";   // folder under root
  std::vector<int> scenes;      // empty = every scene folder of the split
  std::vector<int> object_ids;  // empty = every object
};
Dataset LoadBop(const BopLoadOptions& options);

// The BOP files LoadBop reads, parsed from their text (`file` names each in errors; FormatError
// for anything malformed: the fuzz targets in tests/fuzz call these).
struct BopCamera {
  int width = 0, height = 0;  // camera.json's image size, pixels
};
BopCamera ParseBopCamera(std::string_view text, const std::string& file);
// models/models_info.json: the object ids it has.
std::vector<int> ParseBopModelsInfo(std::string_view text, const std::string& file);

// One annotated object instance in an image (scene_gt.json with scene_gt_info.json).
struct BopInstance {
  int obj_id = 0;
  Mat3 R = Mat3::Identity();  // cam_R_m2c, made the nearest rotation
  Vec3 t = Vec3::Zero();      // cam_t_m2c
  std::optional<Box> bbox;    // bbox_visib, when not empty
  double visib_fract = 1.0;
  int px_count_visib = -1;
};
struct BopImage {
  int id = 0;                          // the image id (the key of the scene's files)
  Mat3 K = Mat3::Identity();           // scene_camera.json's cam_K
  double depth_scale = 0;              // scene_camera.json's depth_scale (mm per step), 0 if none
  std::vector<BopInstance> instances;  // in scene_gt.json's order (its index is the mask's)
};
// One scene's scene_gt.json, scene_gt_info.json and scene_camera.json: every image of
// scene_gt.json, sorted by id.
struct BopSceneText {
  std::string_view gt, gt_info, camera;
  std::string gt_file, gt_info_file, camera_file;
};
std::vector<BopImage> ParseBopScene(const BopSceneText& scene);

// Every object folder under `root` (or root/views_release) holding NNN.png + NNN.npy pairs.
Dataset LoadZero123(const std::filesystem::path& root);

// Every object folder under `root` holding a views.json written by `grop render`.
Dataset LoadRenderFolders(const std::filesystem::path& root);

// Detects the kind of `root` ("bop", "zero123", "grop-render") or throws a clear error naming it.
std::string DetectDatasetKind(const std::filesystem::path& root);

}  // namespace grop
