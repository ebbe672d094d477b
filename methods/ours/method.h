// `--method ours`: the 3D-aware hypothesis-and-verification method as a GROP method, and its
// training objective for `grop train --method ours`.
//
// Inference (paper Sec. 3.3): M uniformly random rotation hypotheses per pair (50,000 by default,
// drawn from Rng(seed, pair id) so results do not depend on threads or order), each scored by the
// verifier; the argmax is the prediction and its score the result's score. `search=fibonacci`
// uses an equivolumetric super-Fibonacci set instead (the same set for every pair);
// `search=coarse-to-fine` scores a coarse super-Fibonacci grid and refines its best candidates
// locally (about 14x fewer score evaluations; see OursMethod::SearchCoarseToFine).
//
// Training (paper Eq. 6-7): per pair, `train_hypotheses` random rotations with the ground truth
// among them; InfoNCE with temperature 0.1 over the scores, positives = hypotheses within 15
// degrees of the ground truth; pairs whose ground-truth angle is 90 degrees or more are left out.
#pragma once

#include <functional>
#include <map>
#include <memory>

#include "grop/learn/trainer.h"
#include "grop/method.h"
#include "grop/random.h"
#include "methods/ours/config.h"
#include "methods/ours/model.h"

namespace grop::ours {

// The weights shipped with GROP (trained by `grop train --method ours` on GROP-Synth).
std::string DefaultWeightsPath();
// The weights of the ablation variant the options name: methods/weights/ours-grop-synth plus
// "-attention-false", "-mask-none" / "-mask-2d", "-aggregation-false" for each non-default
// setting (trained by `grop train --method ours --set attention=false --out THAT_FOLDER`, ...).
std::string VariantWeightsPath(const Options& options);

// Coarse-to-fine search (`search=coarse-to-fine`): score an equivolumetric grid, keep its
// `candidates` best, then `levels` rounds in which each candidate is replaced by the best of
// itself and `refine_samples` rotations within a radius around it (grop::RotationsNear); the
// radius starts at `refine_deg` (about the grid's covering radius) and halves every round.
// Score evaluations: grid + candidates * levels * refine_samples (2,048 + 8 * 3 * 64 = 3,584 by
// default, 14x fewer than brute force's 50,000). Deterministic for a given rng.
struct CoarseToFine {
  int candidates = 8;
  int levels = 3;
  int refine_samples = 64;
  double refine_deg = 20.0;
};
using ScoreFn = std::function<torch::Tensor(const torch::Tensor&)>;  // rots [M, 3, 3] -> [M]
Prediction SearchCoarseToFine(const ScoreFn& score, const torch::Tensor& grid,
                              const CoarseToFine& options, Rng& rng);

// Test-time turn sectors (`turn_sectors=true`): moves each rotation H, a hypothesis for a query
// turned by TurnDeg(t, turns), into the sector of in-plane angles this turn is for, |phi(H)| <=
// 180 / turns degrees, phi = grop::NearestInplaneAngle (the twist about the camera's z axis; a turn
// RotZ(theta) adds theta to it), by H <- RotZ(-k * 360 / turns) H with k = round(phi * turns /
// 360). A left turn keeps the uniform measure of SO(3), so uniform draws stay uniform over the
// sector, and the turns together cover SO(3) once: every hypothesis is scored through the turn
// that brings its in-plane angle nearest to zero, as training's queries were turned (up to
// --inplane-max-deg, 45 for the shipped weights), never through one that leaves it 90 or 180
// degrees away, where the 2D descriptors no longer match.
void FoldIntoTurnSector(std::vector<Mat3>& hypotheses, int turns);

MethodInfo OursMethodInfo();
std::unique_ptr<Method> CreateOursMethod(const Options& options);

// InfoNCE (paper Eq. 6; Chen et al., 2020) per sample: -log(sum_pos exp(s / tau) /
// sum_all exp(s / tau)) for scores [B, M] and a boolean mask of positives [B, M] (every row needs
// at least one), averaged with weights [B] (0 leaves a sample out). each_positive: instead the
// mean over the positives p of -log(exp(p / tau) / (exp(p / tau) + sum_neg exp(s / tau))), every
// positive against the negatives alone (SupCon's multi-positive form without the positives in
// each other's denominators), so that no positive can be left low while another carries the row.
torch::Tensor InfoNce(const torch::Tensor& scores, const torch::Tensor& positive,
                      double temperature, const torch::Tensor& weights, bool each_positive = false);

// The m training hypotheses of one pair before mining: learn::PairHypotheses (the ground truth or
// its positive_samples, then the near and peer negatives) filled with uniform random rotations
// from rng. With both fractions 0 this is the ground truth and m - 1 uniform draws, as the first
// weights were trained.
std::vector<Mat3> TrainingHypotheses(const Mat3& gt, int m, const OursTrainConfig& t, Rng& rng,
                                     const std::vector<Mat3>& peers = {});

// The number of mined negatives among a pair's train_hypotheses: round(mined_fraction * m), at
// most m minus the ground truth (or its positive_samples).
int MinedHypotheses(const OursTrainConfig& t);
// The n highest-scoring of t.mine_hypotheses uniform rotations (drawn from rng) farther than
// t.positive_deg from gt, best first (ties by draw order).
std::vector<Mat3> MineHardNegatives(const ScoreFn& score, const Mat3& gt, int n,
                                    const OursTrainConfig& t, Rng& rng);

class OursLearned : public learn::LearnedModel {
 public:
  OursLearned(const OursConfig& model, const OursTrainConfig& train);
  torch::nn::Module& module() override { return *net_; }
  std::vector<torch::Tensor> EncoderParameters() override;
  std::vector<torch::Tensor> OtherParameters() override;
  torch::Tensor Loss(const learn::Batch& batch) override;
  std::vector<Mat3> Predict(const learn::Batch& batch) override;
  // Over the pairs predicted since the last call: gt_above_all, the share where the ground truth
  // scores above every validation hypothesis; best_minus_gt, the best hypothesis' score minus the
  // ground truth's; gt_minus_10deg, the ground truth's score minus the mean of four rotations 10
  // degrees from it (how sharp the peak is: a score that peaks only at the exact ground truth
  // cannot be found by a search of finitely many hypotheses). Scores of the best turn.
  std::map<std::string, double> TakeValidationStats() override;
  Json Config() const override { return OursModelJson(config_, train_); }
  Json ReadBack(const Json& config) const override;
  int InputSize() const override { return config_.input_size; }
  OursNet& net() { return net_; }

 private:
  OursConfig config_;
  OursTrainConfig train_;
  OursNet net_;
  std::map<std::string, double> val_stats_;
  int64_t val_pairs_ = 0;
};

}  // namespace grop::ours
