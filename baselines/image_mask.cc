#include "baselines/image_mask.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace grop::baselines {

cv::Mat GreyFromRgb(const cv::Mat& rgb) {
  if (rgb.type() == CV_8UC1) return rgb.clone();
  if (rgb.type() != CV_8UC3) throw std::invalid_argument("expected a CV_8UC3 RGB crop");
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  return grey;
}

cv::Mat ContentMask(const cv::Mat& image, int margin_px) {
  cv::Mat padding;
  if (image.channels() == 1) {
    padding = image == 0;
  } else {
    std::vector<cv::Mat> ch;
    cv::split(image, ch);
    padding = ch[0] == 0;
    for (size_t i = 1; i < ch.size(); ++i) padding &= ch[i] == 0;
  }
  const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
  cv::morphologyEx(padding, padding, cv::MORPH_OPEN, k3);
  if (margin_px > 0) {
    const int s = 2 * margin_px + 1;
    cv::dilate(padding, padding, cv::getStructuringElement(cv::MORPH_RECT, {s, s}));
  }
  cv::Mat content;
  cv::bitwise_not(padding, content);
  return content;
}

}  // namespace grop::baselines
