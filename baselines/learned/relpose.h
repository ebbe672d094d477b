// `--method relpose`: the energy-based baseline RelPose (Zhang, Ramanan, Tulsiani, ECCV 2022) as
// PROTOCOL.md describes it, on GROP's shared training stack (grop/learn) and pair encoder.
//
//   pair feature (pair_encoder.h) --Linear--> e_img [E]
//   rotation R (9 entries) --sin/cos at 2^0..2^(L-1)--> 18 L numbers --Linear--> e_rot [E]
//   score(R) = Linear_E->1(LeakyReLU(Linear_E->E(LeakyReLU(Linear_E->E(LeakyReLU(e_img +
//   e_rot))))))
//
// The score is the negative energy of "R is the pair's rotation (query from reference)".
// Training: per batch, `train_queries` - 1 uniform random rotations shared by the batch, plus
// each pair's ground truth as entry 0; loss = -log_softmax(scores)[0] (paper: 36,864 queries;
// fewer here because training runs on CPU). Inference: the argmax over an equivolumetric
// super-Fibonacci grid (50,000 by default), optionally refined by rescoring random rotations
// near the best.
#pragma once

#include <torch/torch.h>

#include <memory>

#include "baselines/learned/config.h"
#include "baselines/learned/pair_encoder.h"
#include "grop/learn/trainer.h"
#include "grop/method.h"

namespace grop::baselines {

// RelPose's positional encoding of rotations [N, 3, 3] (entries row-major) to [N, 18 * freqs]:
// for each entry x, sin(2^k x) for k = 0..freqs-1, then cos(2^k x) for the same k (the layout of
// RelPose's positional_encoding: no factor pi).
torch::Tensor RotationPositionalEncoding(const torch::Tensor& rots, int freqs);

// RelPose's loss: mean over the batch of -log_softmax(scores [B, M], dim 1)[:, 0] (the ground
// truth is entry 0 of every row).
torch::Tensor RelPoseNll(const torch::Tensor& scores);

struct RelPoseNetImpl : torch::nn::Module {
  explicit RelPoseNetImpl(const RelPoseConfig& c);
  torch::Tensor PairEmbedding(const torch::Tensor& ref, const torch::Tensor& qry);  // [B, E]
  torch::Tensor RotationEmbedding(const torch::Tensor& rots);                       // [N, E]
  // Scores [B, M] from pair embeddings [B, E] and rotation embeddings [B, M, E] or [M, E]
  // (shared by every pair).
  torch::Tensor Scores(const torch::Tensor& pair_e, const torch::Tensor& rot_e);

  RelPoseConfig config;
  PairEncoder encoder{nullptr};
  torch::nn::Linear feat_proj{nullptr}, rot_proj{nullptr}, out{nullptr};
  torch::nn::ModuleList hidden;
};
TORCH_MODULE(RelPoseNet);

// The scores [N] of every rotation (embeddings e [N, E]) for one pair embedding pe [1, E], in
// chunks of `chunk` rotations spread over LibTorch's threads (learn::ParallelRanges), as
// `relpose` scores its grid. OpenBLAS runs each chunk's GEMMs on one thread
// (learn::SetTorchThreads) and the chunks' bounds do not depend on the thread count, so neither do
// the scores.
torch::Tensor RelPoseGridScores(RelPoseNet& net, const torch::Tensor& pe, const torch::Tensor& e,
                                int64_t chunk);

class RelPoseLearned : public PairLearned<RelPoseNet, RelPoseConfig> {
 public:
  explicit RelPoseLearned(const RelPoseConfig& c);
  torch::Tensor Loss(const learn::Batch& batch) override;
  std::vector<Mat3> Predict(const learn::Batch& batch) override;

 private:
  torch::Tensor val_grid_;
};

std::string RelPoseDefaultWeightsPath();
// RelPose* (`grop train --method relpose --set encoder=ours`), run by `ours --set head=energy`.
std::string RelPoseStarDefaultWeightsPath();
MethodInfo RelPoseMethodInfo();
std::unique_ptr<Method> CreateRelPoseMethod(const Options& options);

}  // namespace grop::baselines
