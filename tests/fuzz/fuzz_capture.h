// What the capture parsers' fuzz targets (fuzz_colmap_text, fuzz_colmap_binary, fuzz_transforms)
// check of a model that parsed (pairs/capture_formats.h): it is usable by the capture protocol.
#pragma once

#include <cmath>

#include "fuzz_util.h"
#include "pairs/capture_formats.h"

namespace grop::fuzz {

inline void CheckCaptureModel(const pairs::CaptureModel& m, const std::string& file) {
  if (m.frames.empty()) Bug("a model without frames was accepted");
  for (size_t i = 0; i < m.frames.size(); ++i) {
    const pairs::CaptureFrame& f = m.frames[i];
    if (i && !(m.frames[i - 1].name < f.name)) Bug("frames not sorted by name or not unique");
    if (f.camera >= m.cameras.size()) Bug("a frame's camera is out of range");
    if (!IsRotation(f.R, 1e-9)) Bug("a frame's R is not a rotation");
    if (!f.center.allFinite()) Bug("a frame's centre is not finite");
    pairs::CaptureCamera c = m.cameras[f.camera];
    for (double d : c.dist)
      if (!std::isfinite(d)) Bug("a distortion coefficient is not finite");
    // The size the file gives, else one the images could have.
    const int w = c.width > 0 ? c.width : 64, h = c.height > 0 ? c.height : 48;
    if (c.width < 0 || c.height < 0 || (c.width == 0) != (c.height == 0)) Bug("a bad image size");
    ExpectOnly(
        [&] {
          pairs::ResolveCaptureCamera(c, w, h, file, f.where);
          const Mat3 K = c.K();
          if (!K.allFinite() || !(K(0, 0) > 0) || !(K(1, 1) > 0)) Bug("a K that is not usable");
          if (c.width != w || c.height != h) Bug("the resolved size is not the image's");
        },
        file);
  }
}

}  // namespace grop::fuzz
