// Fuzzes the BOP dataset files (grop/datasets.h: what LoadBop reads for `grop make-pairs
// --protocol linemod|lmo`): camera.json, models/models_info.json and one scene's scene_gt.json,
// scene_gt_info.json and scene_camera.json.
//
// Input: the five files' texts in that order, separated by "###" (which JSON cannot hold outside
// strings). What parses must be usable: images sorted by id without repeats, rotations, sizes
// and counts in range.
#include "fuzz_util.h"
#include "grop/datasets.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<std::string> part = fuzz::SplitParts(fuzz::AsText(data, size), "###", 5);
  fuzz::ExpectOnly(
      [&] {
        const BopCamera c = ParseBopCamera(part[0], "fuzz_camera.json");
        if (c.width < 1 || c.height < 1) fuzz::Bug("an image size below 1");
      },
      "fuzz_camera.json");
  fuzz::ExpectOnly([&] { (void)ParseBopModelsInfo(part[1], "fuzz_models_info.json"); },
                   "fuzz_models_info.json");
  fuzz::ExpectOnly(
      [&] {
        const std::vector<BopImage> images =
            ParseBopScene({part[2], part[3], part[4], "fuzz_scene_gt.json",
                           "fuzz_scene_gt_info.json", "fuzz_scene_camera.json"});
        for (size_t i = 0; i < images.size(); ++i) {
          if (i && images[i].id <= images[i - 1].id) fuzz::Bug("images not sorted and unique");
          for (const BopInstance& b : images[i].instances) {
            if (!IsRotation(b.R, 1e-6)) fuzz::Bug("an instance's R is not a rotation");
            if (b.bbox && !(b.bbox->w > 0 && b.bbox->h > 0)) fuzz::Bug("an empty box was kept");
          }
        }
      },
      "fuzz_scene_");
  return 0;
}
