#include "grop/learn/tensor.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

// OpenBLAS's thread count, when OpenBLAS is the BLAS LibTorch links (libopenblas0-pthread).
extern "C" void openblas_set_num_threads(int) __attribute__((weak));

namespace grop::learn {

torch::Tensor CropToTensor(const cv::Mat& rgb, int out) {
  if (rgb.empty() || rgb.type() != CV_8UC3)
    throw std::invalid_argument("CropToTensor: expected an 8-bit 3-channel image");
  cv::Mat img = rgb;
  if (rgb.cols != out || rgb.rows != out)
    cv::resize(rgb, img, cv::Size(out, out), 0, 0,
               out < rgb.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
  if (!img.isContinuous()) img = img.clone();
  torch::Tensor t = torch::from_blob(img.data, {out, out, 3}, torch::kUInt8)
                        .permute({2, 0, 1})
                        .to(torch::kFloat32)
                        .contiguous();
  return t.div_(127.5).sub_(1.0);  // (x / 255 - 0.5) / 0.5
}

torch::Tensor RotationsToTensor(const std::vector<Mat3>& rs) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(rs.size()), 3, 3}, torch::kFloat32);
  auto a = t.accessor<float, 3>();
  for (size_t n = 0; n < rs.size(); ++n)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a[n][i][j] = static_cast<float>(rs[n](i, j));
  return t;
}

Mat3 TensorToRotation(const torch::Tensor& r) {
  const torch::Tensor c = r.to(torch::kFloat64).contiguous().cpu();
  auto a = c.accessor<double, 2>();
  Mat3 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = a[i][j];
  return m;
}

int SetTorchThreads(int n) {
  const int old = torch::get_num_threads();
  torch::set_num_threads(std::max(1, n));
  // Debian's LibTorch does not pass its thread count on to OpenBLAS, whose own pool then runs
  // every sgemm on all cores and spins in sched_yield between them: measured with
  // grop_xfeat_matching_bench, xfeat-lg on 2 instances x 1 thread gave 3.5 pairs/s with OpenBLAS
  // at its default against 9.8 with one OpenBLAS thread each (a third of its time in the
  // kernel's scheduler, perf). Weak: absent with the reference BLAS, then nothing to set.
  if (openblas_set_num_threads) openblas_set_num_threads(std::max(1, n));
  return old;
}

}  // namespace grop::learn
