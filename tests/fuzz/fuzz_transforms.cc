// Fuzzes a NeRF-style transforms.json as `grop make-pairs --protocol capture` reads it
// (ParseTransformsJson, pairs/capture_formats.h). What parses must be usable (fuzz_capture.h):
// every pose a rotation, every camera resolvable to a K with positive focal lengths.
#include "fuzz_capture.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::ExpectOnly(
      [&] {
        const pairs::CaptureModel m =
            pairs::ParseTransformsJson(fuzz::AsText(data, size), "fuzz_transforms.json");
        if (m.cameras.size() != m.frames.size()) fuzz::Bug("one camera per frame expected");
        fuzz::CheckCaptureModel(m, "fuzz_transforms.json");
      },
      "fuzz_transforms.json");
  return 0;
}
