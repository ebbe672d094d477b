#include "methods/ours/method.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <thread>

#include "grop/error.h"
#include "grop/files.h"
#include "grop/learn/modes.h"
#include "grop/learn/tensor.h"
#include "grop/random.h"
#include "grop/virtual_camera.h"
#include "methods/ours/fast_verify.h"

#ifndef GROP_SOURCE_DIR
#define GROP_SOURCE_DIR "."
#endif

namespace grop::ours {

namespace fs = std::filesystem;

std::string DefaultWeightsPath() {
  return std::string(GROP_SOURCE_DIR "/methods/weights/ours-grop-synth/weights.pt");
}

std::string VariantWeightsPath(const Options& o) {
  std::string dir = "ours-grop-synth";
  if (!o.Bool("attention")) dir += "-attention-false";
  if (o.String("mask") != "3d") dir += "-mask-" + o.String("mask");
  if (!o.Bool("aggregation")) dir += "-aggregation-false";
  return std::string(GROP_SOURCE_DIR) + "/methods/weights/" + dir + "/weights.pt";
}

namespace {

class OursMethod : public Method {
 public:
  explicit OursMethod(const Options& o)
      : hypotheses_(o.Int("hypotheses")),
        seed_(static_cast<uint64_t>(o.Int("seed"))),
        chunk_(o.Int("chunk")),
        search_(o.String("search")),
        max_deg_(o.Double("max_deg")),
        turn_sectors_(o.Bool("turn_sectors")),
        mode_deg_(o.Double("mode_deg")),
        mode_candidates_(o.Int("mode_candidates")),
        virtual_camera_(o.Bool("virtual_camera")),
        c2f_{static_cast<int>(o.Int("candidates")), static_cast<int>(o.Int("levels")),
             static_cast<int>(o.Int("refine_samples")), o.Double("refine_deg")} {
    if (max_deg_ < 180 && search_ != "random")
      throw UsageError("ours: max_deg=" + o.Values()["max_deg"].dump() +
                       " needs search=random (the fixed sets cover all of SO(3))");
    if (turn_sectors_ && (search_ != "random" || max_deg_ < 180))
      throw UsageError("ours: turn_sectors=true needs search=random and max_deg=180");
    if (o.String("head") != "cosine")
      throw UsageError("ours: head=" + o.String("head") +
                       " is RelPose* (grop's builtin registry runs it through relpose)");
    const learn::TrainedWeights w =
        learn::LocateWeights("ours", learn::WeightsPath("ours", o), VariantWeightsPath(o));
    learn::CheckWeightsFrame("ours", w, virtual_camera_);
    const std::string config = (w.weights.parent_path() / "config.json").string();
    const Json& net = JsonIn(config).Get(w.model, "net", "model");
    try {
      config_ = OursConfig::FromJson(net);
    } catch (const std::exception& e) {
      throw FormatError(config, "model.net", e.what());
    }
    if (mode_deg_ > 0) {
      // The scores are cosines trained as InfoNCE logits at objective.temperature: the densest
      // mode weighs the hypotheses by softmax(score / temperature), the weights' own distribution.
      try {
        temperature_ =
            OursTrainConfig::FromJson(w.model.value("objective", Json::object())).temperature;
      } catch (const std::exception& e) {
        throw FormatError(config, "model.objective", e.what());
      }
      if (search_ == "coarse-to-fine")
        throw UsageError(
            "ours: mode_deg needs search=random or fibonacci (a scored set to read "
            "the mode from)");
    }
    // The ablation options name the variant the weights must be: a mismatch is an error, never a
    // silent run of another model.
    auto mismatch = [&](const std::string& key, const std::string& want, const std::string& got) {
      if (want != got)
        throw UsageError("ours: the weights at " + w.weights.string() + " were trained with " +
                         key + "=" + got + ", not " + key + "=" + want);
    };
    auto str = [](bool b) { return std::string(b ? "true" : "false"); };
    mismatch("attention", str(o.Bool("attention")), str(config_.attention));
    mismatch("aggregation", str(o.Bool("aggregation")), str(config_.aggregation));
    mismatch("mask", o.String("mask"), config_.mask);
    turns_ = o.Int("turns") > 0 ? static_cast<int>(o.Int("turns")) : config_.turns;
    net_ = OursNet(config_);
    learn::LoadWeights(*net_, w.weights);
    net_->eval();
    learn::SetMethodThreads(o.Int("threads"));
    if (search_ == "fibonacci")
      fixed_ = learn::RotationsToTensor(SuperFibonacciRotations(hypotheses_));
    if (search_ == "coarse-to-fine")
      fixed_ = learn::RotationsToTensor(SuperFibonacciRotations(static_cast<int>(o.Int("coarse"))));
  }

  Prediction Predict(const PairInput& pair) override {
    torch::NoGradGuard ng;
    const torch::Tensor ref =
        learn::CropToTensor(pair.reference.crop, config_.input_size).unsqueeze(0);
    const torch::Tensor qry = learn::CropToTensor(pair.query.crop, config_.input_size).unsqueeze(0);
    // Test-time turns (OursConfig::turns): every turned query against the reference in one batch;
    // the hypotheses are shared out among the turns, so the cost of scoring stays the same.
    const int turns = turns_;
    auto [vr, vq] = net_->Volumes(ref.expand({turns, -1, -1, -1}), TurnQueries(qry, turns), false);
    Prediction best;
    // With mode_deg: every turn's hypotheses in the query's own frame (the turn undone) and their
    // logits, pooled for the densest mode after the loop.
    std::vector<torch::Tensor> pooled_rots, pooled_logits;
    for (int t = 0; t < turns; ++t) {
      const torch::Tensor vqt = vq.slice(0, t, t + 1), vrt = vr.slice(0, t, t + 1);
      // The fast path (precomputed first aggregation layer) whenever the model has the module.
      std::optional<FastVerifier> fast;
      if (FastVerifier::Supports(config_)) fast.emplace(net_, vqt, vrt);
      auto score = [&](const torch::Tensor& rots) {
        return fast ? fast->Score(rots) : net_->Score(vqt, vrt, rots, chunk_);
      };
      const std::string key = pair.pair_id + (t ? "/turn" + std::to_string(t) : "");
      Prediction p;
      if (search_ == "coarse-to-fine") {
        Rng rng(seed_, "ours/coarse-to-fine/" + key);
        p = SearchCoarseToFine(score, fixed_, c2f_, rng);
      } else {
        torch::Tensor rots = fixed_;
        if (search_ == "random") {
          Rng rng(seed_, "ours/hypotheses/" + key);
          const int n = static_cast<int>(std::max<int64_t>(1, hypotheses_ / turns));
          // Within max_deg of the identity once the turn is undone (p.R below): about RotZ(turn).
          std::vector<Mat3> h =
              max_deg_ < 180 ? UniformRotationsWithin(TurnRotation(t, turns), n, max_deg_, rng)
                             : RandomRotations(n, rng);
          if (turn_sectors_) FoldIntoTurnSector(h, turns);
          rots = learn::RotationsToTensor(h);
        }
        const torch::Tensor s = score(rots);
        if (mode_deg_ > 0) {
          const torch::Tensor undo = learn::RotationsToTensor({TurnRotation(t, turns).transpose()});
          pooled_rots.push_back(torch::matmul(undo, rots));
          pooled_logits.push_back(s.to(torch::kFloat64) / temperature_);
        }
        const int64_t b = s.argmax().item<int64_t>();
        p.R = learn::TensorToRotation(rots[b]);
        p.score = s[b].item<double>();
      }
      // The turned query's rotation is RotZ(theta) R_query: undo the turn.
      p.R = TurnRotation(t, turns).transpose() * p.R;
      if (t == 0 || p.score > best.score) best = p;
    }
    if (mode_deg_ > 0) {
      // The densest ball of mode_deg over all turns' hypotheses, and its softmax-weighted centre
      // (grop/learn/modes.h): the region the verifier's scores favour as a whole, not the single
      // hypothesis that scored highest.
      const torch::Tensor rots = torch::cat(pooled_rots), logits = torch::cat(pooled_logits);
      const int64_t m = learn::DensestMode(rots, logits, mode_deg_, mode_candidates_);
      best.R = learn::ModeMean(rots, logits, m, mode_deg_);
      best.score = logits[m].item<double>() * temperature_;
    }
    if (virtual_camera_) best.R = CameraFromCrops(best.R, pair);
    return best;
  }

 private:
  int turns_ = 1;
  int64_t hypotheses_;
  uint64_t seed_;
  int64_t chunk_;
  std::string search_;
  double max_deg_;     // hypotheses within this angle of the identity, degrees (180: all of SO(3))
  bool turn_sectors_;  // each turn scores its own sector of in-plane angles (FoldIntoTurnSector)
  double mode_deg_;    // > 0: the densest mode's centre instead of the argmax, degrees
  int64_t mode_candidates_;
  double temperature_ = 0.1;  // the weights' objective.temperature (with mode_deg)
  bool virtual_camera_;       // grop/virtual_camera.h
  CoarseToFine c2f_;
  OursConfig config_;
  OursNet net_{nullptr};
  torch::Tensor fixed_;
};

}  // namespace

Prediction SearchCoarseToFine(const ScoreFn& score, const torch::Tensor& grid,
                              const CoarseToFine& o, Rng& rng) {
  const torch::Tensor s = score(grid);
  const int64_t k = std::min<int64_t>(o.candidates, s.size(0));
  const torch::Tensor top = std::get<1>(s.topk(k));
  std::vector<Mat3> best;
  std::vector<double> best_s;
  for (int64_t i = 0; i < k; ++i) {
    const int64_t j = top[i].item<int64_t>();
    best.push_back(learn::TensorToRotation(grid[j]));
    best_s.push_back(s[j].item<double>());
  }
  const int64_t n = o.refine_samples;
  double radius = o.refine_deg;
  for (int level = 0; level < o.levels; ++level, radius /= 2) {
    std::vector<Mat3> samples;
    for (const Mat3& c : best)
      for (const Mat3& r : RotationsNear(c, static_cast<int>(n), radius, rng)) samples.push_back(r);
    const torch::Tensor ss = score(learn::RotationsToTensor(samples));
    for (int64_t c = 0; c < k; ++c) {
      const torch::Tensor part = ss.slice(0, c * n, (c + 1) * n);
      const int64_t j = part.argmax().item<int64_t>();
      if (part[j].item<double>() > best_s[c]) {
        best_s[c] = part[j].item<double>();
        best[c] = samples[c * n + j];
      }
    }
  }
  const size_t b = std::max_element(best_s.begin(), best_s.end()) - best_s.begin();
  Prediction p;
  p.R = best[b];
  p.score = best_s[b];
  return p;
}

void FoldIntoTurnSector(std::vector<Mat3>& hypotheses, int turns) {
  if (turns <= 1) return;
  const double step = RadFromDeg(360.0 / turns);
  for (Mat3& h : hypotheses) {
    const double k = std::round(NearestInplaneAngle(h) / step);
    if (k != 0) h = RotZ(-k * step) * h;
  }
}

MethodInfo OursMethodInfo() {
  MethodInfo info;
  info.name = "ours";
  info.description =
      "3D-aware hypothesis and verification (Zhao et al., ICLR 2024): verifier scores random "
      "rotation hypotheses by rotating a learned 3D volume; argmax";
  info.options = {
      learn::WeightsOptionSpec(), learn::CheckpointOptionSpec(),
      OptionSpec::Int("hypotheses", 50000, "rotation hypotheses per pair (paper: 50,000)", 1,
                      10000000),
      OptionSpec::String("search", "random",
                         "random: uniform hypotheses seeded by the pair id; fibonacci: one "
                         "equivolumetric set; coarse-to-fine: a coarse equivolumetric grid, then "
                         "local refinement of its best candidates",
                         {"random", "fibonacci", "coarse-to-fine"}),
      OptionSpec::Int("coarse", 2048, "coarse-to-fine: size of the equivolumetric grid", 1,
                      10000000),
      OptionSpec::Int("candidates", 8, "coarse-to-fine: grid rotations refined", 1, 100000),
      OptionSpec::Int("levels", 3, "coarse-to-fine: refinement rounds (radius halves each)", 0,
                      100),
      OptionSpec::Int("refine_samples", 64, "coarse-to-fine: rotations per candidate per round", 1,
                      1000000),
      OptionSpec::Double("refine_deg", 20.0,
                         "coarse-to-fine: first refinement radius, degrees (about the grid's "
                         "covering radius)",
                         0, 180),
      OptionSpec::Int("seed", 0, "seed of the hypotheses", 0, 1e15),
      OptionSpec::Double("max_deg", 180.0,
                         "random search: hypotheses uniform within this angle of the identity, "
                         "degrees (a prior on the list's pairs, e.g. 90 for lists drawn below 90 "
                         "degrees apart without in-plane turns; 180: all of SO(3))",
                         1, 180),
      OptionSpec::Int("turns", 0,
                      "test-time in-plane turns of the query, 360 / turns degrees apart, best "
                      "score kept (0: the weights' own setting, config.json net.turns)",
                      0, 36),
      OptionSpec::Double("mode_deg", 0.0,
                         "answer the centre of the ball of this radius that holds the most of "
                         "the verifier's softmax mass over all hypotheses (every turn's pooled), "
                         "degrees; 0: the argmax, as the paper (grop/learn/modes.h)",
                         0, 180),
      OptionSpec::Int("mode_candidates", 256,
                      "with mode_deg: the highest-scoring hypotheses whose balls are weighed", 1,
                      10000000),
      OptionSpec::Bool("turn_sectors", false,
                       "with turns > 1, each turned query scores only the hypotheses whose "
                       "in-plane angle (in its own frame) is within 180 / turns degrees of zero, "
                       "so that the turns share SO(3) out instead of each covering all of it "
                       "(random search)"),
      VirtualCameraOptionSpec(),
      OptionSpec::Int("chunk", 2048, "hypotheses scored at once (memory vs. speed)", 1, 1e7),
      learn::ThreadsOptionSpec(),
      // Ablation variants (paper Table 4). Each is a model trained with that setting; the
      // option picks its shipped folder (VariantWeightsPath) and is checked against the weights.
      OptionSpec::Bool("attention", true, "ablation: false = without the attention layers"),
      OptionSpec::String("mask", "3d", "ablation: training-time masking (3d: paper, 2d: RGB, none)",
                         {"3d", "2d", "none"}),
      OptionSpec::Bool("aggregation", true,
                       "ablation: false = cosine on the raw volumes, no aggregation module"),
      OptionSpec::String("head", "cosine",
                         "ablation: energy = RelPose* (RelPose's energy head on this backbone, "
                         "`relpose` with encoder=ours)",
                         {"cosine", "energy"})};
  info.internally_parallel = true;
  return info;
}

std::unique_ptr<Method> CreateOursMethod(const Options& options) {
  return std::make_unique<OursMethod>(options);
}

torch::Tensor InfoNce(const torch::Tensor& scores, const torch::Tensor& positive,
                      double temperature, const torch::Tensor& weights, bool each_positive) {
  const torch::Tensor s = scores / temperature;
  torch::Tensor loss;
  if (each_positive) {
    // -log(e^p / (e^p + sum_neg e^n)) = softplus(logsumexp(neg) - p), averaged over positives.
    const torch::Tensor neg = torch::logsumexp(s.masked_fill(positive, -1e9), 1, true);
    const torch::Tensor per = torch::nn::functional::softplus(neg - s) * positive;
    loss = per.sum(1) / positive.sum(1).clamp_min(1);
  } else {
    const torch::Tensor log_pos = torch::logsumexp(s.masked_fill(~positive, -1e9), 1);
    loss = -(log_pos - torch::logsumexp(s, 1));
  }
  return (loss * weights).sum() / weights.sum().clamp_min(1.0);
}

OursLearned::OursLearned(const OursConfig& model, const OursTrainConfig& train)
    : config_(model), train_(train), net_(model) {
  if (train_.train_scoring == "fast" && !FastVerifier::SupportsTraining(config_))
    throw std::invalid_argument(
        "train_scoring=fast needs the aggregation module with agg_dim 16, 32 or 64");
}

std::vector<torch::Tensor> OursLearned::EncoderParameters() {
  return net_->encoder->parameters();
}

std::vector<torch::Tensor> OursLearned::OtherParameters() {
  std::vector<torch::Tensor> out;
  for (const auto& p : net_->named_parameters())
    if (p.key().rfind("encoder.", 0) != 0) out.push_back(p.value());
  return out;
}

int MinedHypotheses(const OursTrainConfig& t) {
  const int m = t.train_hypotheses;
  const int firsts = std::max(1, t.positive_samples);  // the ground truth or its samples
  return std::clamp(static_cast<int>(std::lround(t.mined_fraction * m)), 0, m - firsts);
}

std::vector<Mat3> MineHardNegatives(const ScoreFn& score, const Mat3& gt, int n,
                                    const OursTrainConfig& t, Rng& rng) {
  if (n <= 0) return {};
  const std::vector<Mat3> cand = RandomRotations(t.mine_hypotheses, rng);
  std::vector<float> s(cand.size());
  {
    const torch::Tensor st = score(learn::RotationsToTensor(cand)).to(torch::kFloat).contiguous();
    std::copy_n(st.data_ptr<float>(), s.size(), s.begin());
  }
  std::vector<int> idx;
  for (int k = 0; k < static_cast<int>(cand.size()); ++k)
    if (GeodesicAngleDeg(cand[k], gt) >= t.positive_deg) idx.push_back(k);
  // Highest scores first; ties by index, so the choice does not depend on the sort's internals.
  const int take = std::min<int>(n, static_cast<int>(idx.size()));
  std::partial_sort(idx.begin(), idx.begin() + take, idx.end(),
                    [&](int a, int b) { return s[a] != s[b] ? s[a] > s[b] : a < b; });
  std::vector<Mat3> out;
  out.reserve(n);
  for (int k = 0; k < take; ++k) out.push_back(cand[idx[k]]);
  // Fewer candidates than asked beyond positive_deg (a tiny mine_hypotheses): uniform draws.
  while (static_cast<int>(out.size()) < n) out.push_back(RandomRotation(rng));
  return out;
}

torch::Tensor OursLearned::Loss(const learn::Batch& batch) {
  const int64_t b = batch.ref.size(0), m = train_.train_hypotheses;
  auto [vr, vq] = net_->Volumes(batch.ref, batch.qry, true);
  const int mined = MinedHypotheses(train_);
  // Hypotheses: the ground truth (or samples within positive_deg of it) first, then (hard
  // negatives, if asked) rotations near it and near the batch's other ground truths, then uniform
  // random rotations, then (if asked) the mined negatives.
  std::vector<Mat3> hyps;
  hyps.reserve(b * m);
  std::vector<float> keep(b, 1.0f);
  std::vector<Mat3> gts;
  for (int64_t i = 0; i < b; ++i) gts.push_back(learn::TensorToRotation(batch.R_gt[i]));
  for (int64_t i = 0; i < b; ++i) {
    const Mat3& gt = gts[i];
    if (DegFromRad(RotationAngle(gt)) >= train_.max_gt_deg) keep[i] = 0;
    Rng rng(train_.seed, "ours/train/" + std::to_string(batch.step) + "/" + batch.pair_ids[i]);
    const std::vector<Mat3> h = TrainingHypotheses(gt, static_cast<int>(m) - mined, train_, rng,
                                                   learn::BatchPeers(gts, i, train_.Draw()));
    hyps.insert(hyps.end(), h.begin(), h.end());
    if (mined > 0) {
      // Scored on this step's volumes (training masks included) by the weights as they are now.
      torch::NoGradGuard ng;
      const torch::Tensor qi = vq.slice(0, i, i + 1).detach(), ri = vr.slice(0, i, i + 1).detach();
      std::optional<FastVerifier> fast;
      if (FastVerifier::Supports(config_)) fast.emplace(net_, qi, ri);
      const ScoreFn score = [&](const torch::Tensor& rots) {
        return fast ? fast->Score(rots) : net_->Score(qi, ri, rots);
      };
      Rng mine_rng(train_.seed,
                   "ours/mine/" + std::to_string(batch.step) + "/" + batch.pair_ids[i]);
      const std::vector<Mat3> hard = MineHardNegatives(score, gt, mined, train_, mine_rng);
      hyps.insert(hyps.end(), hard.begin(), hard.end());
    }
  }
  const torch::Tensor rots = learn::RotationsToTensor(hyps).view({b, m, 3, 3});
  const torch::Tensor gt = batch.R_gt.unsqueeze(1);
  // Geodesic distance to the ground truth: positives within positive_deg (the sampled positives
  // are, by construction; marked so also when float rounding puts one on the boundary).
  const torch::Tensor tr = (rots.transpose(2, 3).matmul(gt)).diagonal(0, 2, 3).sum(-1);
  const torch::Tensor ang = torch::acos(((tr - 1) / 2).clamp(-1, 1)) * (180.0 / M_PI);
  torch::Tensor pos = ang < train_.positive_deg;
  pos.slice(1, 0, std::max(1, train_.positive_samples)).fill_(true);
  const torch::Tensor scores = train_.train_scoring == "fast" ? FastTrainScores(net_, vr, vq, rots)
                                                              : net_->BatchScores(vr, vq, rots);
  return InfoNce(scores, pos, train_.temperature, torch::tensor(keep),
                 train_.positive_loss == "each");
}

std::vector<Mat3> OursLearned::Predict(const learn::Batch& batch) {
  // As the method predicts (test-time turns included), with val_hypotheses shared by the turns.
  // Beside the answer, the score's shape about the ground truth (TakeValidationStats): the ground
  // truth and four rotations 10 degrees from it are scored with the same turned volumes.
  const int64_t b = batch.ref.size(0), turns = config_.turns;
  auto [vr, vq] = net_->Volumes(batch.ref.repeat({turns, 1, 1, 1}),
                                TurnQueries(batch.qry, static_cast<int>(turns)), false);
  std::vector<Mat3> out;
  for (int64_t i = 0; i < b; ++i) {
    Rng rng(train_.seed, "ours/val/" + batch.pair_ids[i]);
    const torch::Tensor rots = learn::RotationsToTensor(RandomRotations(
        static_cast<int>(std::max<int64_t>(1, train_.val_hypotheses / turns)), rng));
    const Mat3 gt = learn::TensorToRotation(batch.R_gt[i]);
    // Probes: the ground truth, then four rotations exactly 10 degrees from it (axes from rng).
    std::vector<Mat3> probes = {gt};
    for (int k = 0; k < 4; ++k) {
      const double z = rng.Normal(), y = rng.Normal(), x = rng.Normal();  // random.h, order
      const Eigen::Vector3d axis(x, y, z);
      probes.push_back(gt *
                       Eigen::AngleAxisd(RadFromDeg(10.0), axis.normalized()).toRotationMatrix());
    }
    double best_s = -1e30, gt_s = -1e30, near_s = 0;
    Mat3 best = Mat3::Identity();
    for (int64_t t = 0; t < turns; ++t) {
      const torch::Tensor qi = vq.slice(0, t * b + i, t * b + i + 1),
                          ri = vr.slice(0, t * b + i, t * b + i + 1);
      // The inference path: validation costs seconds per epoch instead of minutes.
      std::optional<FastVerifier> fast;
      if (FastVerifier::Supports(config_)) fast.emplace(net_, qi, ri);
      auto score = [&](const torch::Tensor& r) {
        return fast ? fast->Score(r) : net_->Score(qi, ri, r);
      };
      const torch::Tensor s = score(rots);
      const int64_t j = s.argmax().item<int64_t>();
      const Mat3 undo = TurnRotation(static_cast<int>(t), static_cast<int>(turns)).transpose();
      if (s[j].item<double>() > best_s) {
        best_s = s[j].item<double>();
        best = undo * learn::TensorToRotation(rots[j]);
      }
      // The turned query's ground truth is undo^T gt.
      std::vector<Mat3> turned;
      for (const Mat3& p : probes) turned.push_back(undo.transpose() * p);
      const torch::Tensor ps = score(learn::RotationsToTensor(turned));
      if (ps[0].item<double>() > gt_s) {
        gt_s = ps[0].item<double>();
        near_s = ps.slice(0, 1).mean().item<double>();
      }
    }
    val_stats_["gt_above_all"] += gt_s > best_s;
    val_stats_["best_minus_gt"] += best_s - gt_s;
    val_stats_["gt_minus_10deg"] += gt_s - near_s;
    ++val_pairs_;
    out.push_back(best);
  }
  return out;
}

Json OursLearned::ReadBack(const Json& config) const {
  // The shape OursModelJson writes: {"method": "ours", "net": ..., "objective": ...}.
  if (!config.is_object() || config.value("method", Json()) != "ours")
    throw std::invalid_argument("not an ours model");
  return OursModelJson(OursConfig::FromJson(config.value("net", Json::object())),
                       OursTrainConfig::FromJson(config.value("objective", Json::object())));
}

std::map<std::string, double> OursLearned::TakeValidationStats() {
  std::map<std::string, double> out;
  for (const auto& [k, v] : val_stats_) out[k] = v / std::max<int64_t>(1, val_pairs_);
  val_stats_.clear();
  val_pairs_ = 0;
  return out;
}

std::vector<Mat3> TrainingHypotheses(const Mat3& gt, int m, const OursTrainConfig& t, Rng& rng,
                                     const std::vector<Mat3>& peers) {
  std::vector<Mat3> h = learn::PairHypotheses(gt, m, t.Draw(), rng, peers);
  while (static_cast<int>(h.size()) < m) h.push_back(RandomRotation(rng));
  return h;
}

}  // namespace grop::ours
