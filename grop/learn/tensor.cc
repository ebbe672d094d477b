#include "grop/learn/tensor.h"

#include <exception>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <thread>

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

torch::Tensor RgbToUnitTensor(const cv::Mat& rgb) {
  if (rgb.empty() || rgb.type() != CV_8UC3)
    throw std::invalid_argument("RgbToUnitTensor: expected an 8-bit 3-channel image");
  const cv::Mat c = rgb.isContinuous() ? rgb : rgb.clone();
  // .to() copies, so the tensor does not point into `c` once it is returned.
  return torch::from_blob(c.data, {c.rows, c.cols, 3}, torch::kUInt8)
      .permute({2, 0, 1})
      .to(torch::kFloat32)
      .div(255.0);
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
  // OpenBLAS always runs on one thread; LibTorch's own ops use the n.
  // - Determinism: a multi-threaded OpenBLAS sgemm's result changes in the last bits with its
  //   thread count (measured: [64, 64] x [64, 1024] up to 1e-5 apart between 1 and 2 threads).
  //   On one thread it is the same whatever n is, and rows must not depend on the thread count
  //   (README, Determinism).
  // - Speed: Debian's LibTorch does not pass its thread count on to OpenBLAS, whose own pool then
  //   ran every sgemm on all cores and spun in sched_yield between them: measured with
  //   grop_xfeat_matching_bench, xfeat-lg on 2 instances x 1 thread gave 3.5 pairs/s with OpenBLAS
  //   at its default against 9.8 with one OpenBLAS thread each (a third of its time in the
  //   kernel's scheduler, perf).
  // Weak: absent with the reference BLAS (single-threaded), then nothing to set.
  if (openblas_set_num_threads) openblas_set_num_threads(1);
  return old;
}

void ParallelRanges(int64_t n, int64_t threads, int64_t grain,
                    const std::function<void(int64_t, int64_t)>& fn) {
  if (n <= 0) return;
  const int64_t t = std::max<int64_t>(1, std::min(threads, n / std::max<int64_t>(1, grain)));
  const bool grad = torch::GradMode::is_enabled();
  std::mutex mu;
  std::exception_ptr first;
  auto run = [&](int64_t begin, int64_t end) {
    try {
      torch::AutoGradMode mode(grad);
      fn(begin, end);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mu);
      if (!first) first = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int64_t i = 1; i < t; ++i) pool.emplace_back(run, n * i / t, n * (i + 1) / t);
  run(0, n / t);
  for (auto& th : pool) th.join();
  if (first) std::rethrow_exception(first);
}

}  // namespace grop::learn
