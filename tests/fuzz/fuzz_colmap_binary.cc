// Fuzzes COLMAP's binary model as `grop make-pairs --protocol capture` reads it
// (ParseColmapBinary, pairs/capture_formats.h): cameras.bin and images.bin, separated by "###" in
// the input (the seeds are real files joined so). What parses must be usable (fuzz_capture.h).
#include "fuzz_capture.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<std::string> part = fuzz::SplitParts(fuzz::AsText(data, size), "###", 2);
  fuzz::ExpectOnly(
      [&] {
        const pairs::CaptureModel m =
            pairs::ParseColmapBinary(part[0], "fuzz_cameras.bin", part[1], "fuzz_images.bin");
        if (m.format != "colmap-binary") fuzz::Bug("wrong format name");
        fuzz::CheckCaptureModel(m, "fuzz_images.bin");
      },
      "fuzz_");
  return 0;
}
