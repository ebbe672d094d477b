// Fuzzes COLMAP's text model as `grop make-pairs --protocol capture` reads it (ParseColmapText,
// pairs/capture_formats.h): cameras.txt and images.txt, separated by "###" in the input. What
// parses must be usable (fuzz_capture.h).
#include "fuzz_capture.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<std::string> part = fuzz::SplitParts(fuzz::AsText(data, size), "###", 2);
  fuzz::ExpectOnly(
      [&] {
        const pairs::CaptureModel m =
            pairs::ParseColmapText(part[0], "fuzz_cameras.txt", part[1], "fuzz_images.txt");
        if (m.format != "colmap-text") fuzz::Bug("wrong format name");
        fuzz::CheckCaptureModel(m, "fuzz_images.txt");
      },
      "fuzz_");
  return 0;
}
