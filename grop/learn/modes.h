// Reading an answer off a scored set of rotation hypotheses, shared by the methods that score
// many rotations (`ours`'s verifier, methods/ours/method.h; RelPose's energy,
// baselines/learned/relpose.h) instead of taking the plain argmax.
//
// The scores are logits of the model's own distribution over the hypotheses (softmax(logits)):
// RelPose's energies are InfoNCE logits at temperature 1, `ours`'s cosine scores divided by its
// training temperature (objective.temperature, 0.1). With uniform hypotheses, the softmax mass of
// the hypotheses within a ball is the model's probability that the rotation lies in that ball.
#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "grop/rotation.h"

namespace grop::learn {

// The posterior mean of one mode: the rotations of `rots` [N, 3, 3] within `mode_deg` degrees of
// rots[best], weighted by softmax(logits [N]) over them, averaged entry by entry and projected
// onto SO(3) (the chordal L2 mean, NearestRotation). Why: trained with positives drawn over a ball
// about the ground truth, each held above the negatives, a score is a plateau over that ball and
// its argmax lands anywhere on it; the plateau's centre is the estimate. Rotations beyond
// mode_deg (another mode) do not pull it.
Mat3 ModeMean(const torch::Tensor& rots, const torch::Tensor& logits, int64_t best,
              double mode_deg);

// The densest mode: among the `candidates` hypotheses of highest logit, the index of the one
// whose ball of `mode_deg` degrees holds the most softmax mass of all N hypotheses (ties: the
// higher logit, then the lower index). With uniform hypotheses that ball is the model's most
// probable region of that radius, which for mode_deg = 30 is the answer most likely to be
// within 30 degrees (Acc@30); the argmax is where one hypothesis scored highest, which noisy
// scores (real crops) can put on an isolated spike. candidates >= N scores every hypothesis's
// ball; 1 returns the argmax. Cost: candidates x N traces.
int64_t DensestMode(const torch::Tensor& rots, const torch::Tensor& logits, double mode_deg,
                    int64_t candidates);

}  // namespace grop::learn
