// Conversions between GROP's OpenCV/Eigen types and LibTorch tensors, shared by every learned
// method (the 3D-aware verifier, RelPose, regression) so that all of them see identical inputs.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <opencv2/core.hpp>
#include <vector>

#include "grop/rotation.h"

namespace grop::learn {

// An 8-bit RGB crop (CV_8UC3, size x size) to a float tensor [3, out, out] normalised with mean
// 0.5 and std 0.5 (PROTOCOL.md, Crop): (x / 255 - 0.5) / 0.5. Resized with area averaging when
// `out` differs from the crop size (the encoder's internal input size).
torch::Tensor CropToTensor(const cv::Mat& rgb, int out);

// An 8-bit RGB image (CV_8UC3, any size) to a float tensor [3, H, W] in [0, 1] (x / 255): the
// input of the pretrained XFeat network (nets/xfeat.h), for every method that runs it on a crop.
torch::Tensor RgbToUnitTensor(const cv::Mat& rgb);

// Rotations to a float tensor [n, 3, 3] and back.
torch::Tensor RotationsToTensor(const std::vector<Mat3>& rs);
Mat3 TensorToRotation(const torch::Tensor& r);  // [3, 3]

// Sets LibTorch's intra-op threads (at least 1) and OpenBLAS's to 1 when it is the BLAS (a
// threaded sgemm's result depends on its thread count), and returns the previous count.
int SetTorchThreads(int n);

// fn(begin, end) over [0, n) split into at most `threads` contiguous ranges of at least `grain`
// items, each on its own std::thread (the caller's thread runs the first): this LibTorch build's
// at::parallel_for runs on one thread. The worker threads get the caller's grad mode (LibTorch
// keeps it per thread); the first exception thrown is rethrown here after every range ended.
// Results must not depend on the split (they do not when each item is computed alone).
void ParallelRanges(int64_t n, int64_t threads, int64_t grain,
                    const std::function<void(int64_t, int64_t)>& fn);

}  // namespace grop::learn
