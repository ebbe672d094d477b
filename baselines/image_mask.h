// What the feature-matching baselines see of a crop: its grey image and the mask of its content.
//
// A crop (crop.h) is zero outside the cropped box, and renders on a black background are zero
// outside the object: matches there are meaningless (the edge of the padding is a straight,
// artificial contour), so detectors and grids only use the content mask.
#pragma once

#include <opencv2/core.hpp>

namespace grop::baselines {

// CV_8U grey image of a CV_8UC3 RGB crop (or a copy of a CV_8U one).
cv::Mat GreyFromRgb(const cv::Mat& rgb);

// CV_8U mask, 255 where the crop has content: pixels that are exactly zero in every channel form
// the padding; isolated zero pixels (up to 2 px wide) inside the content are kept (a morphological
// opening of the padding), and the padding is then grown by `margin_px` so that a feature's
// support does not straddle the artificial edge.
cv::Mat ContentMask(const cv::Mat& image, int margin_px);

}  // namespace grop::baselines
