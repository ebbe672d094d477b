#include "baselines/learned/relpose.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

#include "baselines/learned/turn_back.h"
#include "grop/error.h"
#include "grop/learn/modes.h"
#include "grop/learn/tensor.h"
#include "grop/learn/weights_file.h"
#include "grop/random.h"
#include "grop/rotation.h"
#include "grop/virtual_camera.h"
#include "methods/ours/method.h"

#ifndef GROP_SOURCE_DIR
#define GROP_SOURCE_DIR "."
#endif

namespace grop::baselines {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

torch::Tensor RotationPositionalEncoding(const torch::Tensor& rots, int freqs) {
  const torch::Tensor x = rots.reshape({rots.size(0), 9, 1});
  const torch::Tensor f = torch::pow(2.0, torch::arange(freqs, rots.options()));  // [L]
  const torch::Tensor spectrum = x * f;                                           // [N, 9, L]
  return torch::stack({spectrum.sin(), spectrum.cos()}, 2).reshape({rots.size(0), -1});
}

torch::Tensor RelPoseNll(const torch::Tensor& scores) {
  return -torch::log_softmax(scores, 1).select(1, 0).mean();
}

RelPoseNetImpl::RelPoseNetImpl(const RelPoseConfig& c) : config(c) {
  c.Check();
  encoder = register_module("encoder", PairEncoder(c.pair));
  feat_proj = register_module("feat_proj", nn::Linear(c.pair.FeatureDim(), c.embed_dim));
  rot_proj = register_module("rot_proj", nn::Linear(18 * c.freqs, c.embed_dim));
  for (int i = 0; i < c.layers; ++i) hidden->push_back(nn::Linear(c.embed_dim, c.embed_dim));
  register_module("hidden", hidden);
  out = register_module("out", nn::Linear(c.embed_dim, 1));
}

torch::Tensor RelPoseNetImpl::PairEmbedding(const torch::Tensor& ref, const torch::Tensor& qry) {
  return feat_proj(encoder(ref, qry));
}

torch::Tensor RelPoseNetImpl::RotationEmbedding(const torch::Tensor& rots) {
  return rot_proj(RotationPositionalEncoding(rots, config.freqs));
}

torch::Tensor RelPoseNetImpl::Scores(const torch::Tensor& pair_e, const torch::Tensor& rot_e) {
  const torch::Tensor r = rot_e.dim() == 2 ? rot_e.unsqueeze(0) : rot_e;  // [1 or B, M, E]
  torch::Tensor h = pair_e.unsqueeze(1) + r;
  for (const auto& layer : *hidden) h = layer->as<nn::Linear>()->forward(F::leaky_relu(h));
  return out(F::leaky_relu(h)).squeeze(-1);
}

RelPoseLearned::RelPoseLearned(const RelPoseConfig& c) : PairLearned(c) {
  val_grid_ = learn::RotationsToTensor(SuperFibonacciRotations(c.val_rotations));
}

torch::Tensor RelPoseLearned::Loss(const learn::Batch& batch) {
  const int64_t b = batch.ref.size(0);
  const int k = config_.positive_samples;
  const learn::HypothesisDraw draw = config_.Draw();
  // Each pair's own first queries (its ground truth or k rotations near it, then the near and
  // peer negatives: learn::PairHypotheses), then one set of uniform queries shared by the batch.
  // The shared ones are drawn first from the step's stream, then each pair's in batch order (the
  // order the seed fixes; without near and peer negatives the draws of the earlier releases).
  const int own = draw.Count(config_.train_queries, b > 1);
  Rng rng(config_.seed, "relpose/train/" + std::to_string(batch.step));
  const torch::Tensor shared =
      learn::RotationsToTensor(RandomRotations(config_.train_queries - own, rng));
  const torch::Tensor e_shared = net_->RotationEmbedding(shared);  // [M - own, E]
  const torch::Tensor pair_e = net_->PairEmbedding(batch.ref, batch.qry);
  if (own == 1) {  // k = 0 and no hard negatives: RelPose's objective
    const torch::Tensor e_gt = net_->RotationEmbedding(batch.R_gt);  // [B, E]
    const torch::Tensor rot_e =
        torch::cat({e_gt.unsqueeze(1), e_shared.unsqueeze(0).expand({b, -1, -1})}, 1);
    return RelPoseNll(net_->Scores(pair_e, rot_e));
  }
  std::vector<Mat3> gts, drawn;
  for (int64_t i = 0; i < b; ++i) gts.push_back(learn::TensorToRotation(batch.R_gt[i]));
  drawn.reserve(b * own);
  for (int64_t i = 0; i < b; ++i) {
    const std::vector<Mat3> r = learn::PairHypotheses(gts[i], config_.train_queries, draw, rng,
                                                      learn::BatchPeers(gts, i, draw));
    drawn.insert(drawn.end(), r.begin(), r.end());
  }
  const torch::Tensor own_rots = learn::RotationsToTensor(drawn).view({b, own, 3, 3});
  const torch::Tensor e_own =
      net_->RotationEmbedding(own_rots.view({b * own, 3, 3})).view({b, own, -1});  // [B, own, E]
  const torch::Tensor rot_e =
      torch::cat({e_own, e_shared.unsqueeze(0).expand({b, -1, -1})}, 1);  // [B, M, E]
  const torch::Tensor scores = net_->Scores(pair_e, rot_e);
  if (k == 0) {
    // The exact ground truth (query 0) against everything else, as RelPose; the near negatives
    // only sharpen it.
    return RelPoseNll(scores);
  }
  // Positives: the k sampled ones, and any other query within positive_deg of the ground truth
  // (trace(R_gt^T R) > 1 + 2 cos(positive_deg)).
  const torch::Tensor gt = batch.R_gt.to(shared.dtype());
  const torch::Tensor tr_own = torch::einsum("bij,bmij->bm", {gt, own_rots.to(shared.dtype())});
  const torch::Tensor tr_shared = torch::einsum("bij,mij->bm", {gt, shared});
  const double min_tr = 1.0 + 2.0 * std::cos(config_.positive_deg * M_PI / 180.0);
  torch::Tensor positive = torch::cat({tr_own, tr_shared}, 1) > min_tr;
  positive.slice(1, 0, k).fill_(true);
  return ours::InfoNce(scores, positive, 1.0, torch::ones({b}), true);
}

std::vector<Mat3> RelPoseLearned::Predict(const learn::Batch& batch) {
  // The grid's embedding depends on the weights: recomputed for every validation batch.
  const torch::Tensor grid_e = net_->RotationEmbedding(val_grid_);
  const torch::Tensor best =
      net_->Scores(net_->PairEmbedding(batch.ref, batch.qry), grid_e).argmax(1);
  std::vector<Mat3> out;
  for (int64_t i = 0; i < best.size(0); ++i)
    out.push_back(learn::TensorToRotation(val_grid_[best[i].item<int64_t>()]));
  return out;
}

std::string RelPoseDefaultWeightsPath() {
  return std::string(GROP_SOURCE_DIR "/methods/weights/relpose-grop-synth/weights.pt");
}

std::string RelPoseStarDefaultWeightsPath() {
  return std::string(GROP_SOURCE_DIR "/methods/weights/relpose-star-grop-synth/weights.pt");
}

torch::Tensor RelPoseGridScores(RelPoseNet& net, const torch::Tensor& pe, const torch::Tensor& e,
                                int64_t chunk) {
  const int64_t n = (e.size(0) + chunk - 1) / chunk;
  std::vector<torch::Tensor> parts(static_cast<size_t>(n));
  learn::ParallelRanges(n, torch::get_num_threads(), 1, [&](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c)
      parts[c] = net->Scores(pe, e.slice(0, c * chunk, (c + 1) * chunk))[0];
  });
  return torch::cat(parts);
}

namespace {

class RelPoseMethod : public Method {
 public:
  explicit RelPoseMethod(const Options& o)
      : chunk_(o.Int("chunk")),
        refine_(static_cast<int>(o.Int("refine"))),
        refine_deg_(o.Double("refine_deg")),
        seed_(static_cast<uint64_t>(o.Int("seed"))),
        turn_back_(TurnBackOptions::Read(o)),
        mode_deg_(o.Double("mode_deg")),
        fuse_energy_(o.String("turn_back_fuse") == "energy"),
        virtual_camera_(o.Bool("virtual_camera")) {
    if (fuse_energy_ && refine_ > 0)
      throw UsageError("relpose: turn_back_fuse=energy does not combine with refine > 0");
    std::tie(config_, net_) = LoadTrained<RelPoseNet, RelPoseConfig>(
        "relpose", learn::WeightsPath("relpose", o), RelPoseDefaultWeightsPath(), o.Int("threads"),
        virtual_camera_);
    // The grid and its embedding are the same for every pair: made once.
    torch::NoGradGuard ng;
    grid_ = learn::RotationsToTensor(SuperFibonacciRotations(static_cast<int>(o.Int("rotations"))));
    grid_e_ = net_->RotationEmbedding(grid_);
    if (fuse_energy_) {
      // FusedPass's turns d (degrees) and the grid turned by -d, embedded: RotZ(-d) G.
      turn_deg_ = TurnBackOffsetsDeg(turn_back_.spread_deg, turn_back_.turns);
      for (double d : turn_deg_) {
        const torch::Tensor back =
            learn::RotationsToTensor({RotZ(-RadFromDeg(d))}).to(grid_.dtype())[0];
        turned_e_.push_back(d == 0.0 ? grid_e_
                                     : net_->RotationEmbedding(torch::matmul(back, grid_)));
      }
    }
  }

  Prediction Predict(const PairInput& pair) override {
    torch::NoGradGuard ng;
    const int s = config_.pair.backbone.input_size;
    const torch::Tensor ref = learn::CropToTensor(pair.reference.crop, s).unsqueeze(0);
    Prediction p;
    const auto answer = [&](const cv::Mat& query_crop) {
      p = Search(pair.pair_id,
                 net_->PairEmbedding(ref, learn::CropToTensor(query_crop, s).unsqueeze(0)));
      return p.R;
    };
    const Mat3 first = answer(pair.query.crop);
    if (fuse_energy_ && turn_back_.passes > 0) {
      p.R = first;
      for (int i = 0; i < turn_back_.passes; ++i) p = FusedPass(ref, pair.query.crop, p.R);
    } else {
      // The score is the last search's (of the turned-back query when turn_back > 0).
      p.R = RefineByTurningBack(pair.query.crop, first, turn_back_, answer);
    }
    if (virtual_camera_) p.R = CameraFromCrops(p.R, pair);
    return p;
  }

 private:
  // One turn-back pass of `turn_back_fuse=energy`: the query crop turned back by a = phi + d for
  // d in {-spread, 0, +spread} (phi: R's in-plane angle; spread 0: d = 0 alone), and one
  // distribution over the candidates RotZ(phi) G (G: the grid) from all of them. The answer for a
  // turned query is RotZ(a) R', R' the turned query's own answer (as RefineByTurningBack composes
  // it), so candidate RotZ(phi) g is scored by the turned query's energy at
  // RotZ(-a) RotZ(phi) g = RotZ(-d) g: the grid turned by -d, whose embeddings are made once
  // (turned_e_). Each turn's scores are normalised by their log-softmax over the grid and summed,
  // a product of the turns' distributions; the answer is RotZ(phi) times its argmax (with
  // mode_deg, the mode's mean, as Search), its score the summed log-probability there. With
  // spread 0 that is exactly the plain turn-back pass.
  Prediction FusedPass(const torch::Tensor& ref, const cv::Mat& query_crop, const Mat3& R) {
    const int s = config_.pair.backbone.input_size;
    const double phi = NearestInplaneAngle(R);
    torch::Tensor total;
    for (size_t t = 0; t < turned_e_.size(); ++t) {
      const double a = phi + RadFromDeg(turn_deg_[t]);
      const torch::Tensor pe = net_->PairEmbedding(
          ref,
          learn::CropToTensor(TurnCropAboutCentre(query_crop, -DegFromRad(a)), s).unsqueeze(0));
      const torch::Tensor lp =
          torch::log_softmax(RelPoseGridScores(net_, pe, turned_e_[t], chunk_), 0);
      total = t == 0 ? lp : total + lp;
    }
    const int64_t best = total.argmax().item<int64_t>();
    Prediction p;
    const Mat3 g = mode_deg_ > 0 ? learn::ModeMean(grid_, total, best, mode_deg_)
                                 : learn::TensorToRotation(grid_[best]);
    p.R = RotZ(phi) * g;
    p.score = total[best].item<double>();
    return p;
  }

  // The argmax over the grid for one pair embedding, then the optional local refinement.
  Prediction Search(const std::string& pair_id, const torch::Tensor& pe) {
    const torch::Tensor scores = RelPoseGridScores(net_, pe, grid_e_, chunk_);
    const int64_t best = scores.argmax().item<int64_t>();
    Prediction p;
    p.R = learn::TensorToRotation(grid_[best]);
    p.score = scores[best].item<double>();
    // The energy is a plateau over the training positives' ball and its argmax lands anywhere on
    // it (median error 11.7 degrees on the held-out in-plane pairs; a uniform draw in a 15-degree
    // ball: 11.9): the plateau's centre is the estimate (grop/learn/modes.h).
    if (mode_deg_ > 0) p.R = learn::ModeMean(grid_, scores, best, mode_deg_);
    if (refine_ > 0) {
      // Local refinement: random rotations near the grid's best, rescored; keeps the best.
      Rng rng(seed_, "relpose/refine/" + pair_id);
      const torch::Tensor near =
          learn::RotationsToTensor(RotationsNear(p.R, refine_, refine_deg_, rng));
      const torch::Tensor ns = net_->Scores(pe, net_->RotationEmbedding(near))[0];
      const int64_t nb = ns.argmax().item<int64_t>();
      if (ns[nb].item<double>() > p.score) {
        p.R = learn::TensorToRotation(near[nb]);
        p.score = ns[nb].item<double>();
      }
    }
    return p;
  }

 private:
  int64_t chunk_;
  int refine_;
  double refine_deg_;
  uint64_t seed_;
  TurnBackOptions turn_back_;
  double mode_deg_;
  bool fuse_energy_;
  bool virtual_camera_;  // grop/virtual_camera.h
  RelPoseConfig config_;
  RelPoseNet net_{nullptr};
  torch::Tensor grid_, grid_e_;
  std::vector<double> turn_deg_;         // turn_back_fuse=energy: FusedPass's turns, degrees
  std::vector<torch::Tensor> turned_e_;  // ... and the embeddings of the grid turned back by each
};

}  // namespace

MethodInfo RelPoseMethodInfo() {
  MethodInfo info;
  info.name = "relpose";
  info.description =
      "RelPose (Zhang et al., ECCV 2022): energy-based scores of an equivolumetric rotation "
      "grid from the pair's features; argmax";
  info.options = {
      learn::WeightsOptionSpec(), learn::CheckpointOptionSpec(),
      OptionSpec::Int("rotations", 50000, "equivolumetric (super-Fibonacci) grid size", 1,
                      10000000),
      OptionSpec::Int("refine", 0, "rotations rescored near the grid's best (0: off)", 0, 10000000),
      OptionSpec::Double("refine_deg", 5.0, "largest angle of the refinement set, degrees", 0, 180),
      OptionSpec::Int("seed", 0, "seed of the refinement set", 0, 1e15),
      // 15 since December 18 (with turn_back_spread 10, the retrained weights): on the held-out
      // training objects' in-plane pairs Acc@15 84.2 -> 86.3, family Acc@30 26.9 both (543
      // pairs; README, "Test-time turn-back").
      OptionSpec::Double("mode_deg", 15.0,
                         "answer the softmax-weighted mean of the grid rotations within this "
                         "many degrees of the argmax, degrees (0: the argmax)",
                         0, 180),
      // Not a speed-only option: OpenBLAS's sums for a rotation depend on how many are scored
      // with it, so another chunk moves the answers in their last digits (about 1e-9 in R on
      // the full list's first 8 pairs, 2500 against 1000 and 333; December 24). The threads do
      // not: the chunks are fixed pieces spread over them.
      OptionSpec::Int("chunk", 2500,
                      "rotations scored at once per thread (memory vs. speed; the chunks are "
                      "spread over the threads; another value changes the answers' last digits)",
                      1, 1e7)};
  // The turn-back's options, then how a pass fuses its turns. 1 pass: on the held-out training
  // objects' in-plane pairs Acc@15 60.5 -> 71.1, on their family pairs Acc@30 23.4 -> 26.2 (543
  // pairs; README, "Test-time turn-back"). Spread (with the weights retrained December 18): 10
  // took in-plane Acc@15 77.3 -> 84.2, family Acc@30 26.7 -> 26.9; with mode_deg 15, 20 against
  // 10: in-plane Acc@15 86.3 -> 88.6, family Acc@30 26.9 -> 27.1. 4 searches a pair instead of 2.
  for (const OptionSpec& spec : TurnBackOptions{1, 20.0, 3}.Specs()) info.options.push_back(spec);
  info.options.push_back(
      OptionSpec::String("turn_back_fuse", "mean",
                         "how a turn-back pass combines its turned queries: mean (the chordal "
                         "mean of their answers) or energy (the argmax of their summed "
                         "log-probabilities on one grid)",
                         {"mean", "energy"}));
  info.options.push_back(VirtualCameraOptionSpec());
  info.options.push_back(learn::ThreadsOptionSpec());
  info.input_files = [](const Options& o) {
    return learn::WeightsInputFiles(learn::WeightsPath("relpose", o), RelPoseDefaultWeightsPath());
  };
  info.internally_parallel = true;
  return info;
}

std::unique_ptr<Method> CreateRelPoseMethod(const Options& options) {
  return std::make_unique<RelPoseMethod>(options);
}

}  // namespace grop::baselines
