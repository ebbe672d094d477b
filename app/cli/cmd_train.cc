// grop train --method ours|relpose|regress --pairs TRAIN.json --out DIR [...]
#include <algorithm>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "baselines/learned/regress.h"
#include "baselines/learned/relpose.h"
#include "app/cli/commands.h"
#include "grop/error.h"
#include "grop/files.h"
#include "grop/learn/trainer.h"
#include "grop/pair_list.h"
#include "grop/runner.h"
#include "grop/sha256.h"
#include "methods/ours/method.h"
#include "reports/plots.h"
#include "torch/cuda.h"

namespace grop::cli {

namespace {

namespace fs = std::filesystem;

// The learning curve of a training folder, read from its train.log (which a resumed run appends
// to): validation Acc@30 against the global step, with the identity's floor; written as
// validation.csv and plotted as validation.svg / .png (gnuplot; skipped with a note without it).
void WriteValidationCurve(const fs::path& out) {
  std::ifstream log(out / "train.log");
  std::string line;
  double floor = -1;
  int64_t global = 0;
  std::vector<std::pair<int64_t, double>> points;
  while (std::getline(log, line)) {
    std::istringstream in(line);
    std::string w1, w2, w3;
    in >> w1;
    if (w1 == "validation") {
      in >> w2 >> w3 >> w3 >> floor;  // "validation floor: identity val_acc30 F"
      continue;
    }
    if (w1 != "epoch") continue;
    int64_t epoch = 0;
    in >> epoch >> w2;
    if (w2 == "step") {  // "epoch E step S/N loss ..."
      char slash = 0;
      int64_t step = 0, steps = 0;
      in >> step >> slash >> steps;
      global = (epoch - 1) * steps + step;
    } else if (w2 == "val_acc30") {
      double acc = 0;
      in >> acc;
      points.emplace_back(global, acc);
    }
  }
  if (points.empty()) return;
  std::ostringstream csv;
  csv << "step,val_acc30,identity_acc30\n";
  for (const auto& [step, acc] : points) csv << step << "," << acc << "," << floor << "\n";
  WriteFileAtomic(out / "validation.csv", csv.str());
  reports::PlotSpec plot;
  plot.name = "validation";
  plot.title = "validation Acc@30 (held-out training objects)";
  plot.xlabel = "training step";
  plot.ylabel = "Acc@30 (%)";
  plot.xmax = static_cast<double>(points.back().first) * 1.05 + 1;
  double top = floor;
  reports::PlotSeries model{"model", 0, reports::PlotSeries::kLinesPoints, {}};
  for (const auto& [step, acc] : points) {
    model.points.push_back({static_cast<double>(step), acc, 0, 0});
    top = std::max(top, acc);
  }
  plot.ymax = std::min(100.0, std::max(10.0, top * 1.25));
  plot.series.push_back(model);
  if (floor >= 0)
    plot.series.push_back(
        {"identity", 1, reports::PlotSeries::kLines, {{0, floor, 0, 0}, {plot.xmax, floor, 0, 0}}});
  try {
    reports::RenderPlot(plot, out);
  } catch (const IoError& e) {
    std::cerr << "grop train: no validation plot (" << OneLine(e.what()) << ")\n";
  }
}

struct TrainArgs {
  std::string method = "ours", pairs, out, backgrounds;
  std::vector<std::string> sets;
  learn::TrainOptions train;
  int val_objects = -1;
  int loader_threads = 1;
  uint64_t seed = 0;
  std::string val_inplane = "auto";
  std::string device = "cpu";
  double inplane_prob = 0.5;       // training queries turned in-plane (PROTOCOL.md: half of them)
  double inplane_max_deg = 180.0;  // by U(-max, max) degrees
  double shared_turn_prob = 0.0;   // both views turned by one shared angle
  double occlude_prob = 0.0;       // per view: another view's object pasted over it
  double photometric_prob = 0.0;   // per view: colour, blur and noise (learn/data.h)
  bool virtual_camera = false;     // ground truths between the crops' virtual cameras
  std::string init;                // weights the run starts from (a curriculum's earlier stage)
};

// Whether validation turns each query in-plane (DataOptions::inplane_all): "auto" follows the
// family of the training list, whose test lists turn their queries by U(-180, 180) for the
// Objaverse protocol and GROP-Synth (which uses it), and not for LINEMOD.
bool ValidationTurnsQueries(const std::string& setting, const PairList& list) {
  if (setting != "auto") return setting == "on";
  const Json& name = list.protocol.contains("name") ? list.protocol["name"] : Json();
  return name == "synth" || name == "objaverse";
}

// The objects of `list`, comma-separated, at most 5 then "and N more" (for the log).
std::string ObjectNames(const PairList& list) {
  const std::vector<std::string> objects = list.Objects();
  std::string out;
  for (size_t i = 0; i < objects.size() && i < 5; ++i) out += (i ? ", " : "") + objects[i];
  if (objects.size() > 5) out += " and " + std::to_string(objects.size() - 5) + " more";
  return out;
}

// The leaves of a nested configuration by full path ("net.backbone.input_size"), for --set.
void CollectLeaves(Json& j, const std::string& path, std::map<std::string, Json*>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string full = path.empty() ? it.key() : path + "." + it.key();
    if (it->is_object())
      CollectLeaves(*it, full, out);
    else if (full != "method")
      out[full] = &*it;
  }
}

// --set key=value on a method's training configuration (model and objective), parsed by the
// type of the default value. `key` is a leaf's name ("input_size") or the end of its dotted path
// ("backbone.encoder"); a name found at several depths sets the shallowest (relpose's
// `encoder` is net.encoder, its backbone's is backbone.encoder), and two at the same depth are
// ambiguous.
void ApplySets(const std::vector<std::string>& sets, const std::string& method, Json& config) {
  std::map<std::string, Json*> leaves;
  CollectLeaves(config, "", leaves);
  for (const auto& kv : sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw UsageError("--set expects key=value, got \"" + kv + "\"");
    const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
    std::vector<std::string> found;
    size_t depth = std::string::npos;
    for (const auto& [full, leaf] : leaves) {
      const bool tail = full.size() > k.size() && full[full.size() - k.size() - 1] == '.' &&
                        full.compare(full.size() - k.size(), k.size(), k) == 0;
      if (full != k && !tail) continue;
      const size_t d = std::count(full.begin(), full.end(), '.');
      if (d < depth) found.clear(), depth = d;
      if (d == depth) found.push_back(full);
    }
    if (found.empty()) {
      std::set<std::string> known;
      for (const auto& [full, leaf] : leaves) known.insert(full.substr(full.rfind('.') + 1));
      std::string list;
      for (const auto& name : known) list += (list.empty() ? "" : " ") + name;
      throw UsageError("train --method " + method + ": no option \"" + k + "\" (options: " + list +
                       ")");
    }
    if (found.size() > 1)
      throw UsageError("train --method " + method + ": option \"" + k + "\" is ambiguous (" +
                       found[0] + ", " + found[1] + ")");
    const std::string& path = found.front();
    Json& target = *leaves.at(path);
    try {
      size_t used = 0;
      if (target.is_boolean()) {
        if (v != "true" && v != "false") throw std::invalid_argument("bool");
        target = v == "true";
        used = v.size();
      } else if (target.is_number_integer()) {
        target = std::stoll(v, &used);
      } else if (target.is_number()) {
        target = std::stod(v, &used);
      } else {
        target = v;
        used = v.size();
      }
      if (used != v.size()) throw std::invalid_argument("trailing characters");
    } catch (const std::logic_error&) {
      throw UsageError("--set " + kv + ": bad value for " + path);
    }
  }
}

// A trainable method: its default configuration (as config.json's "model" writes it), and how
// to build it from an edited one.
struct Trainable {
  Json defaults;
  std::function<std::unique_ptr<learn::LearnedModel>(const Json&)> make;
};

Trainable TrainableMethod(const std::string& method) {
  using Model = std::unique_ptr<learn::LearnedModel>;
  if (method == "ours")
    return {ours::OursModelJson(ours::OursConfig{}, ours::OursTrainConfig{}),
            [](const Json& j) -> Model {
              return std::make_unique<ours::OursLearned>(
                  ours::OursConfig::FromJson(j.at("net")),
                  ours::OursTrainConfig::FromJson(j.at("objective")));
            }};
  if (method == "relpose")
    return {
        baselines::RelPoseConfig{}.ToJson(), [](const Json& j) -> Model {
          return std::make_unique<baselines::RelPoseLearned>(baselines::RelPoseConfig::FromJson(j));
        }};
  if (method == "regress")
    return {
        baselines::RegressConfig{}.ToJson(), [](const Json& j) -> Model {
          return std::make_unique<baselines::RegressLearned>(baselines::RegressConfig::FromJson(j));
        }};
  throw UsageError("grop train: method \"" + method +
                   "\" cannot be trained (trainable: ours, relpose, regress)");
}

int RunTrain(TrainArgs a) {
  // Ctrl-C or SIGTERM stops at the next step: the epoch in progress is given up and checkpoint.pt
  // stays that of the last whole epoch (it is replaced atomically at each epoch's end), so
  // --resume continues exactly; exit 130. A second signal kills at once (the files are still
  // whole: every one of them is written to a temporary name and renamed).
  const StopOnSignals stop_on_signals;
  // The training loop, the data and the fast verifier are CPU code; no GPU build of GROP has been
  // run, so CUDA is refused with the reason rather than tried.
  if (a.device == "cuda")
    throw UsageError(
        torch::cuda::is_available()
            ? "--device cuda: this LibTorch sees a GPU, but GROP's training loop runs on the CPU "
              "only (not yet ported or tested on CUDA)"
            : "--device cuda: this LibTorch has no CUDA (Debian's libtorch-dev is built for the "
              "CPU only) or sees no GPU; train with --device cpu");
  // One training per folder: a second one (or a second --resume) stops here.
  const OutputLock output_lock = OutputLock::Acquire(a.out);
  Trainable t = TrainableMethod(a.method);
  Json config = t.defaults;
  if (config.contains("objective") && config["objective"].contains("seed"))
    config["objective"]["seed"] = a.seed;
  ApplySets(a.sets, a.method, config);
  std::unique_ptr<learn::LearnedModel> model;
  torch::manual_seed(a.seed);  // initial weights and training-time masks
  try {
    model = t.make(config);
  } catch (const std::exception& e) {  // invalid_argument from Check, json errors
    throw UsageError("train --method " + a.method + ": " + e.what());
  }
  // --init: start from another run's weights (same model configuration), e.g. a curriculum's
  // earlier stage; recorded with its sha256 in config.json's "data" (so --resume asks for the
  // same file). On --resume the checkpoint's weights replace them, as they would any start.
  std::string init_sha;
  if (!a.init.empty()) {
    try {
      learn::LoadWeights(model->module(), a.init);
      init_sha = Sha256Hex(ReadFile(a.init));
    } catch (const std::exception& e) {
      throw UsageError("--init " + a.init + ": not weights of this model (" + e.what() + ")");
    }
  }
  const PairList list = ReadPairList(a.pairs);
  const int objects = static_cast<int>(list.Objects().size());
  const int val_objects = a.val_objects >= 0 ? a.val_objects : std::max(1, objects / 10);
  auto [train_list, val_list] = learn::SplitByObject(list, val_objects);
  learn::DataOptions d;
  d.input_size = model->InputSize();
  d.backgrounds = a.backgrounds;
  d.seed = a.seed;
  d.threads = a.loader_threads;
  d.inplane_prob = a.inplane_prob;
  d.inplane_max_deg = a.inplane_max_deg;
  d.shared_turn_prob = a.shared_turn_prob;
  d.occlude_prob = a.occlude_prob;
  d.photometric_prob = a.photometric_prob;
  d.virtual_camera = a.virtual_camera;
  learn::PairData train(train_list, d);
  d.augment = false;
  d.inplane_all = ValidationTurnsQueries(a.val_inplane, list);
  learn::PairData val(val_list, d);
  a.train.out = a.out;
  a.train.data = {{"pairs", a.pairs},
                  {"sha256", list.sha256},
                  {"val_objects", val_objects},
                  {"seed", a.seed},
                  {"crop_size", d.crop_size},
                  {"inplane_prob", d.inplane_prob},
                  {"inplane_max_deg", d.inplane_max_deg},
                  {"background_prob", d.background_prob},
                  {"val_inplane", d.inplane_all},
                  {"backgrounds", a.backgrounds.empty() ? "procedural noise" : a.backgrounds},
                  {"loader_threads", a.loader_threads}};
  // Recorded only when used, so that runs made before it existed still resume (their key).
  if (d.shared_turn_prob > 0) a.train.data["shared_turn_prob"] = d.shared_turn_prob;
  if (a.occlude_prob > 0) a.train.data["occlude_prob"] = a.occlude_prob;
  if (a.photometric_prob > 0) a.train.data["photometric_prob"] = a.photometric_prob;
  if (a.virtual_camera) a.train.data["virtual_camera"] = true;
  if (!a.init.empty()) a.train.data["init"] = {{"weights", a.init}, {"sha256", init_sha}};
  std::cerr << "training " << a.method << " on " << train.size() << " pairs ("
            << objects - val_objects << " objects), validating on " << val.size() << " pairs of "
            << val_objects << " held-out training objects (" << ObjectNames(val_list) << ")"
            << (d.inplane_all ? " (each query turned in-plane, as in the test lists)" : "") << "\n";
  const auto s = learn::Train(*model, train, val, a.train);
  WriteValidationCurve(a.train.out);
  if (s.interrupted) {
    std::cerr << "grop train: interrupted; " << (a.train.out / "checkpoint.pt").string()
              << " keeps the last whole epoch: run the same command with --resume to continue\n";
    return 130;
  }
  std::cout << "trained " << s.epochs_done << " epochs; best validation Acc@30 " << s.best_val_acc30
            << "% at epoch " << s.best_epoch << "; weights in "
            << (a.train.out / "weights.pt").string() << "\n";
  return 0;
}

}  // namespace

Command AddTrainCommand(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* sub = app.add_subcommand("train", kTrainSummary);
  sub->add_option("--method", a->method, "Method to train")
      ->check(CLI::IsMember({"ours", "relpose", "regress"}));
  sub->add_option("--pairs", a->pairs, "Training pair list")->required()->check(CLI::ExistingFile);
  sub->add_option("--out", a->out,
                  "Output folder (weights.pt, config.json, checkpoint.pt, train.log)")
      ->required();
  sub->add_option("--set", a->sets, "Model or objective option key=value (repeatable)");
  sub->add_option("--val-objects", a->val_objects,
                  "Training objects held out for validation (default: a tenth, at least 1)");
  sub->add_option("--epochs", a->train.epochs, "Epochs")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--batch", a->train.batch_size, "Pairs per step")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--steps-per-epoch", a->train.steps_per_epoch, "Steps per epoch (0: one pass)")
      ->capture_default_str();
  sub->add_option("--lr", a->train.lr, "Learning rate (encoder: x encoder-lr-scale)")
      ->capture_default_str();
  sub->add_option("--encoder-lr-scale", a->train.encoder_lr_scale, "Encoder learning-rate factor")
      ->capture_default_str();
  sub->add_option("--decay-at", a->train.decay_at, "Fraction of epochs after which lr x0.1")
      ->capture_default_str();
  sub->add_option("--val-pairs", a->train.val_pairs, "Validation pairs per epoch")
      ->capture_default_str();
  sub->add_option("--threads", a->train.threads, "LibTorch threads (0: all cores)")
      ->capture_default_str();
  sub->add_option("--loader-threads", a->loader_threads, "Threads making each batch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--backgrounds", a->backgrounds, "Folder of background images (default: noise)");
  sub->add_option("--max-hours", a->train.max_hours, "Stop after this many hours (0: no limit)")
      ->capture_default_str();
  sub->add_flag("--keep-epochs", a->train.keep_epochs,
                "Also write each epoch's weights as OUT/epoch-N.pt, to compare epochs on other "
                "lists (grop run --set weights=OUT/epoch-N.pt)");
  sub->add_option("--seed", a->seed, "Seed of initialisation, order, augmentation, hypotheses")
      ->capture_default_str();
  sub->add_option("--val-inplane", a->val_inplane,
                  "Turn each validation query in-plane by a seeded U(-180, 180), as the test "
                  "lists of GROP-Synth and Objaverse do (auto: for those lists)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "on", "off"}));
  sub->add_option("--inplane-prob", a->inplane_prob,
                  "Share of training queries turned in-plane by U(-180, 180) (PROTOCOL.md: 0.5; "
                  "1 matches the GROP-Synth and Objaverse test lists, which turn every query)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--inplane-max-deg", a->inplane_max_deg,
                  "Training turns drawn from U(-max, max) degrees (validation always turns as "
                  "the test lists do)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  sub->add_option("--shared-turn-prob", a->shared_turn_prob,
                  "Share of training pairs whose two views are both turned by one shared angle "
                  "U(-180, 180), the ground truth conjugated (absolute orientation uninformative)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--occlude-prob", a->occlude_prob,
                  "Share of training views with another training view's object pasted over "
                  "them (its longer side 0.3-0.7 of the box, its centre in the box): occlusion, "
                  "as on real LM-O")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--photometric-prob", a->photometric_prob,
                  "Share of training views whose colours are jittered (brightness, contrast, "
                  "saturation, channel gains), then blurred and noised half the time each: the "
                  "look of real crops, which renders lack")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub->add_flag("--virtual-camera", a->virtual_camera,
                "Train on the rotations between the crops' virtual cameras (the cameras looking "
                "through each crop's centre; grop/virtual_camera.h) instead of the cameras': "
                "run the weights with --set virtual_camera=true");
  sub->add_option("--device", a->device, "Where to train (cuda: refused, see the README)")
      ->capture_default_str()
      ->check(CLI::IsMember({"cpu", "cuda"}));
  sub->add_option("--init", a->init,
                  "Start from these weights (weights.pt or checkpoint.pt of a run with the same "
                  "model options), e.g. a curriculum's earlier stage")
      ->check(CLI::ExistingFile);
  sub->add_flag("--resume", a->train.resume, "Continue from OUT/checkpoint.pt");
  return {sub, [a] { return RunTrain(*a); }};
}

}  // namespace grop::cli
