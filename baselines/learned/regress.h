// `--method regress`: direct regression of the relative rotation (the paper's "Regress"
// baseline) on GROP's shared training stack and pair encoder: pair feature (pair_encoder.h) ->
// MLP (Linear F->H, LeakyReLU, Linear H->H, LeakyReLU, Linear H->6) -> the continuous 6D
// representation of Zhou et al. (CVPR 2019) -> a rotation by Gram-Schmidt; trained with the
// geodesic loss (the angle of R_pred^T R_gt).
//
// head "turns" (pair features correlation and matches, whose blocks compare the reference with
// the query turned by theta_k = ours::TurnDeg(k, corr_turns)): one MLP (Linear D->H, LeakyReLU,
// Linear H->H, LeakyReLU, Linear H->7) applied to each block alone, D = the feature's length /
// corr_turns. Its first six outputs are the 6D of R_k, the rotation from the reference to the
// turned query, so RotZ(-theta_k) R_k is a candidate for the pair's; its seventh is a logit. The
// answer is the Gram-Schmidt of the softmax-weighted mean of the candidates' first two columns.
// Why: the turn a pair needs moves its informative block; one head per block position would have
// to learn the same comparison four times, and a plain MLP trained on self pairs turned
// U(-180, 180) did not learn it at all, while it did learn turns of +-45 degrees
// (docs/experiments.md, "Making the learned methods learn").
#pragma once

#include <torch/torch.h>

#include <memory>

#include "baselines/learned/config.h"
#include "baselines/learned/pair_encoder.h"
#include "grop/learn/trainer.h"
#include "grop/method.h"

namespace grop::baselines {

// 6D [B, 6] = two 3-vectors (a1, a2) to rotations [B, 3, 3] whose columns are
// b1 = a1 / |a1|, b2 = normalise(a2 - (b1 . a2) b1), b3 = b1 x b2 (Zhou et al., 2019, Sec. 4.2):
// always a proper rotation.
torch::Tensor Rotation6D(const torch::Tensor& x);

// Mean geodesic angle (radians) between rotations [B, 3, 3]; the cosine is clamped inside
// (-1, 1) so that the gradient stays finite at 0 and 180 degrees.
torch::Tensor GeodesicLoss(const torch::Tensor& pred, const torch::Tensor& gt);

struct RegressNetImpl : torch::nn::Module {
  explicit RegressNetImpl(const RegressConfig& c);
  torch::Tensor forward(const torch::Tensor& ref, const torch::Tensor& qry);  // [B, 3, 3]

  RegressConfig config;
  PairEncoder encoder{nullptr};
  torch::nn::Sequential head{nullptr};
  torch::Tensor undo_turn;  // head "turns": RotZ(-theta_k) [corr_turns, 3, 3]
};
TORCH_MODULE(RegressNet);

class RegressLearned : public PairLearned<RegressNet, RegressConfig> {
 public:
  using PairLearned::PairLearned;
  torch::Tensor Loss(const learn::Batch& batch) override;
  std::vector<Mat3> Predict(const learn::Batch& batch) override;
};

std::string RegressDefaultWeightsPath();
MethodInfo RegressMethodInfo();
std::unique_ptr<Method> CreateRegressMethod(const Options& options);

}  // namespace grop::baselines
