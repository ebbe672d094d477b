// grop train --method ours --pairs TRAIN.json --out DIR [...]
#include <iostream>
#include <memory>

#include "grop/cli/commands.h"
#include "grop/error.h"
#include "grop/learn/trainer.h"
#include "grop/pair_list.h"
#include "methods/ours/method.h"

namespace grop::cli {

namespace {

struct TrainArgs {
  std::string method = "ours", pairs, out, backgrounds;
  std::vector<std::string> sets;
  learn::TrainOptions train;
  int val_objects = -1;
  int loader_threads = 1;
  uint64_t seed = 0;
};

// --set key=value for the model (OursConfig) and objective (OursTrainConfig) of `ours`.
void ApplySets(const std::vector<std::string>& sets, ours::OursConfig& net,
               ours::OursTrainConfig& obj) {
  Json j = net.ToJson();
  for (const auto& kv : sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw UsageError("--set expects key=value, got \"" + kv + "\"");
    const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
    try {
      if (k == "train_hypotheses")
        obj.train_hypotheses = std::stoi(v);
      else if (k == "val_hypotheses")
        obj.val_hypotheses = std::stoi(v);
      else if (k == "temperature")
        obj.temperature = std::stod(v);
      else if (k == "positive_deg")
        obj.positive_deg = std::stod(v);
      else if (!j.contains(k))
        throw UsageError("train --method ours: no option \"" + k + "\" (model: " + [&] {
          std::string s;
          for (auto it = j.begin(); it != j.end(); ++it) s += it.key() + " ";
          return s;
        }() + "; objective: train_hypotheses val_hypotheses temperature positive_deg)");
      else if (j[k].is_boolean())
        j[k] = (v == "true" || v == "1");
      else if (j[k].is_number_integer())
        j[k] = std::stoi(v);
      else if (j[k].is_number())
        j[k] = std::stod(v);
      else
        j[k] = v;
    } catch (const std::logic_error&) {
      throw UsageError("--set " + kv + ": bad value");
    }
  }
  try {
    net = ours::OursConfig::FromJson(j);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (obj.train_hypotheses < 2) throw UsageError("train_hypotheses must be at least 2");
}

int RunTrain(TrainArgs a) {
  if (a.method != "ours")
    throw UsageError("grop train: method \"" + a.method + "\" cannot be trained (trainable: ours)");
  const PairList list = ReadPairList(a.pairs);
  const int objects = static_cast<int>(list.Objects().size());
  const int val_objects = a.val_objects >= 0 ? a.val_objects : std::max(1, objects / 10);
  auto [train_list, val_list] = learn::SplitByObject(list, val_objects);
  ours::OursConfig net;
  ours::OursTrainConfig obj;
  obj.seed = a.seed;
  ApplySets(a.sets, net, obj);
  learn::DataOptions d;
  d.input_size = net.input_size;
  d.backgrounds = a.backgrounds;
  d.seed = a.seed;
  d.threads = a.loader_threads;
  learn::PairData train(train_list, d);
  d.augment = false;
  learn::PairData val(val_list, d);
  a.train.out = a.out;
  torch::manual_seed(a.seed);
  ours::OursLearned model(net, obj);
  std::cerr << "training ours on " << train.size() << " pairs (" << objects - val_objects
            << " objects), validating on " << val.size() << " pairs of " << val_objects
            << " held-out training objects\n";
  const auto s = learn::Train(model, train, val, a.train);
  std::cout << "trained " << s.epochs_done << " epochs; best validation Acc@30 " << s.best_val_acc30
            << "% at epoch " << s.best_epoch << "; weights in "
            << (a.train.out / "weights.pt").string() << "\n";
  return 0;
}

}  // namespace

Command AddTrainCommand(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* sub = app.add_subcommand(
      "train",
      "Train a learned method on a training pair list (grop make-pairs --split train); the "
      "checkpoint is chosen on held-out training objects");
  sub->add_option("--method", a->method, "Method to train")->check(CLI::IsMember({"ours"}));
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
  sub->add_option("--seed", a->seed, "Seed of initialisation, order, augmentation, hypotheses")
      ->capture_default_str();
  sub->add_flag("--resume", a->train.resume, "Continue from OUT/checkpoint.pt");
  return {sub, [a] { return RunTrain(*a); }};
}

}  // namespace grop::cli
