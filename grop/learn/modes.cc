#include "grop/learn/modes.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "grop/learn/tensor.h"

namespace grop::learn {
namespace {

// The geodesic angle's bound through the trace: angle(A, B) <= d exactly when
// trace(A^T B) >= 1 + 2 cos(d), with a slack of 1e-12 for rounding. Every ball also holds its own
// centre explicitly: the hypotheses are float tensors, whose rows are unit to about 1e-7, so
// trace(R^T R) is 3 only to about 3e-7, and a ball of less than about 0.05 degrees (a bound
// within that of 3) could otherwise miss its centre. From a tenth of a degree up the bound is far
// below every self-trace and the explicit centre changes nothing (RelPose's mode_deg 15).
double MinTrace(double mode_deg) {
  return 1.0 + 2.0 * std::cos(mode_deg * M_PI / 180.0) - 1e-12;
}

}  // namespace

Mat3 ModeMean(const torch::Tensor& rots, const torch::Tensor& logits, int64_t best,
              double mode_deg) {
  const torch::Tensor r = rots.to(torch::kFloat64), s = logits.to(torch::kFloat64);
  // trace(R_best^T R_i) = sum of the entries of R_best * R_i.
  const torch::Tensor tr = (r * r[best].unsqueeze(0)).sum({1, 2});
  torch::Tensor in = tr >= MinTrace(mode_deg);
  in[best] = true;  // its own centre, explicitly (MinTrace)
  const torch::Tensor w = torch::softmax(s.index({in}), 0);
  const torch::Tensor mean = (w.view({-1, 1, 1}) * r.index({in})).sum(0);
  return NearestRotation(TensorToRotation(mean));
}

int64_t DensestMode(const torch::Tensor& rots, const torch::Tensor& logits, double mode_deg,
                    int64_t candidates) {
  const int64_t n = rots.size(0);
  const int64_t k = std::clamp<int64_t>(candidates, 1, n);
  const torch::Tensor s = logits.to(torch::kFloat64);
  // The candidates in descending logit, ties by index (a stable sort), so that the first of
  // equal masses below is the higher logit, then the lower index.
  const torch::Tensor order = std::get<1>(s.sort(/*stable=*/true, 0, /*descending=*/true));
  const torch::Tensor cand = order.slice(0, 0, k);
  // Weights exp(logit - max): the softmax without its normaliser, which every ball shares.
  const torch::Tensor w = (s - s.max()).exp();
  const torch::Tensor r = rots.to(torch::kFloat64).reshape({n, 9});
  // traces [c, N] = R_c : R_i (entries' dot product) = trace(R_c^T R_i), 32 candidates at a time
  // so that the [c, N] temporaries stay a few MB (50,000 hypotheses: 12.8 MB a block).
  const double min_tr = MinTrace(mode_deg);
  std::vector<torch::Tensor> masses;
  for (int64_t i = 0; i < k; i += 32) {
    const torch::Tensor block = cand.slice(0, i, i + 32);
    const torch::Tensor tr = r.index_select(0, block).matmul(r.t());
    // Each candidate's own column set explicitly (MinTrace).
    const torch::Tensor in = (tr >= min_tr).scatter_(1, block.unsqueeze(1), true);
    masses.push_back(in.to(torch::kFloat64).matmul(w));
  }
  const torch::Tensor mass = torch::cat(masses);
  // argmax returns the first maximum.
  return cand[mass.argmax().item<int64_t>()].item<int64_t>();
}

}  // namespace grop::learn
