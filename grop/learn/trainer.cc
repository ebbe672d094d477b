#include "grop/learn/trainer.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <iostream>
#include <mutex>
#include <thread>

#include <ATen/CPUGeneratorImpl.h>

#include "grop/allocator.h"
#include "grop/error.h"
#include "grop/files.h"
#include "grop/learn/tensor.h"
#include "grop/rotation.h"
#include "grop/runner.h"  // StopRequested: Ctrl-C / SIGTERM under `grop train`

namespace grop::learn {

namespace fs = std::filesystem;

Json TrainOptions::ToJson() const {
  return {{"epochs", epochs},
          {"batch_size", batch_size},
          {"steps_per_epoch", steps_per_epoch},
          {"lr", lr},
          {"encoder_lr_scale", encoder_lr_scale},
          {"weight_decay", weight_decay},
          {"decay_at", decay_at},
          {"val_pairs", val_pairs},
          {"threads", threads},
          {"max_hours", max_hours}};
}

void SaveWeights(torch::nn::Module& m, const fs::path& path, bool half) {
  torch::serialize::OutputArchive ar;
  for (const auto& p : m.named_parameters())
    ar.write(p.key(), half ? p.value().detach().to(torch::kHalf) : p.value().detach());
  for (const auto& b : m.named_buffers()) {
    const bool floating = b.value().is_floating_point();
    ar.write(b.key(), half && floating ? b.value().to(torch::kHalf) : b.value(), true);
  }
  const std::string tmp = path.string() + ".tmp";
  ar.save_to(tmp);
  fs::rename(tmp, path);
}

namespace {

// A tensor "a.b.w" of a checkpoint written by Module::save, which nests one archive per
// submodule ("a", then "b") instead of SaveWeights' flat dotted names. Read through our own walk
// rather than Module::load, which replaces a tensor of another shape without a word.
bool ReadNested(torch::serialize::InputArchive& ar, const std::string& name, torch::Tensor& v,
                bool buffer) {
  const size_t dot = name.find('.');
  if (dot == std::string::npos) return ar.try_read(name, v, buffer);
  torch::serialize::InputArchive sub;
  return ar.try_read(name.substr(0, dot), sub) && ReadNested(sub, name.substr(dot + 1), v, buffer);
}

}  // namespace

void LoadWeights(torch::nn::Module& m, const fs::path& path) {
  if (!fs::exists(path)) throw IoError(path.string() + ": no such weights file");
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path.string());
  } catch (const c10::Error& e) {
    throw FormatError(path.string(), "", "not a GROP weights file");
  }
  torch::NoGradGuard ng;
  c10::IValue meta;
  const bool checkpoint = ar.try_read("meta", meta);  // written by Train, not SaveWeights
  auto load = [&](const std::string& name, torch::Tensor& t, bool buffer) {
    torch::Tensor v;
    if (!(checkpoint ? ReadNested(ar, name, v, buffer) : ar.try_read(name, v, buffer)))
      throw FormatError(path.string(), name, "missing (weights of another configuration?)");
    if (v.sizes() != t.sizes())
      throw FormatError(path.string(), name,
                        "has another shape (weights of another configuration?)");
    t.copy_(v.to(t.dtype()));
  };
  for (auto& p : m.named_parameters()) load(p.key(), p.value(), false);
  for (auto& b : m.named_buffers()) load(b.key(), b.value(), true);
}

OptionSpec WeightsOptionSpec() {
  return OptionSpec::String("weights", "", "weights file (config.json beside it); empty: shipped");
}

OptionSpec CheckpointOptionSpec() {
  return OptionSpec::String("checkpoint", "",
                            "a training's checkpoint.pt (its last epoch; config.json beside it) "
                            "instead of weights");
}

std::string WeightsPath(const std::string& method, const Options& o) {
  const std::string w = o.String("weights"), c = o.String("checkpoint");
  if (!w.empty() && !c.empty()) throw UsageError(method + ": set weights or checkpoint, not both");
  return c.empty() ? w : c;
}

OptionSpec ThreadsOptionSpec() {
  OptionSpec s = OptionSpec::Int("threads", 0, "LibTorch threads (0: every core)", 0, 1024);
  // The methods' results do not depend on it: tests/app/torch_methods_test.cc (ours, relpose,
  // regress) and tests/baselines/xfeat_matching_test.cc (xfeat-lg, xfeat-dense).
  s.affects_results = false;
  return s;
}

int SetMethodThreads(int64_t threads_option) {
  const int n = threads_option > 0
                    ? static_cast<int>(threads_option)
                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  SetTorchThreads(n);
  return n;
}

namespace {

// Acc@30 (percent) on the first `max_pairs` validation pairs of `model`, or of the identity
// rotation when `model` is null: the floor a model must beat (validation pairs are under 90
// degrees before any in-plane turn, so the identity is far from chance on them).
double Acc30(LearnedModel* model, PairData& val, int max_pairs, int batch_size) {
  const size_t n = std::min<size_t>(val.size(), static_cast<size_t>(std::max(0, max_pairs)));
  if (n == 0) return -1;
  if (model) model->module().eval();
  torch::NoGradGuard ng;
  int good = 0;
  for (size_t i = 0; i < n; i += batch_size) {
    std::vector<size_t> idx;
    for (size_t j = i; j < std::min(n, i + batch_size); ++j) idx.push_back(j);
    const Batch b = val.Make(idx, 0);
    const auto pred = model ? model->Predict(b) : std::vector<Mat3>(idx.size(), Mat3::Identity());
    for (size_t k = 0; k < pred.size(); ++k)
      good += GeodesicAngleDeg(pred[k], TensorToRotation(b.R_gt[k])) < 30.0;
  }
  return 100.0 * good / n;
}

// What must be the same for --resume to continue a run as if it had never stopped: the model
// and objective, the optimiser's schedule and the data (the list's bytes, the held-out objects,
// seed, augmentation). Left out: threads and wall-time limits, the list's path (a moved list is
// the same list), and the epoch count (raising it continues a finished run; the step decay then
// follows the new count, which the run says on stderr).
Json ResumeKey(const Json& model, const Json& train, const Json& data) {
  Json key = {{"model", model}, {"train", train}, {"data", data}};
  for (const char* k : {"threads", "max_hours", "epochs"}) key["train"].erase(k);
  for (const char* k : {"pairs", "loader_threads"}) key["data"].erase(k);
  return key;
}

// The differences between the run in OUT and the one asked for, one "path: was A, now B" per
// line (nlohmann's JSON Patch diff gives the paths); empty when --resume may continue.
// Options added after a run was made compare at the value that run had (its stored key or
// config.json predates them): the model's through model.ReadBack (each configuration's defaults
// are what older runs ran with), the data's here: inplane_max_deg (180), shared_turn_prob and
// occlude_prob (0), virtual_camera (false).
std::string ResumeMismatch(Json before, Json now, const LearnedModel& model) {
  for (Json* key : {&before, &now}) {
    if (key->contains("data") && (*key)["data"].is_object()) {
      Json& d = (*key)["data"];
      if (!d.contains("inplane_max_deg")) d["inplane_max_deg"] = 180.0;
      for (const char* added : {"shared_turn_prob", "occlude_prob"})
        if (d.contains(added) && d[added] == 0.0) d.erase(added);
      if (d.contains("virtual_camera") && d["virtual_camera"] == false) d.erase("virtual_camera");
    }
    if (key->contains("model")) {
      try {
        (*key)["model"] = model.ReadBack((*key)["model"]);
      } catch (const std::exception&) {
        // Another method's model, or one this code cannot read: compared as written, so the
        // difference is listed.
      }
    }
  }
  // Checkpoints of runs that predate the "data" record (the shipped weights) compare the rest.
  if (before["data"].is_null() || before["data"].empty()) {
    before.erase("data");
    now.erase("data");
  }
  std::string out;
  for (const Json& op : Json::diff(before, now)) {
    const Json::json_pointer at(op.at("path").get<std::string>());
    const std::string was = before.contains(at) ? before.at(at).dump() : "(absent)";
    const std::string is = now.contains(at) ? now.at(at).dump() : "(absent)";
    out += "\n  " + at.to_string().substr(1) + ": checkpoint " + was + ", now " + is;
  }
  return out;
}

}  // namespace

TrainSummary Train(LearnedModel& model, PairData& train, PairData& val, const TrainOptions& o) {
  if (train.size() == 0) throw UsageError("the training list has no pairs");
  fs::create_directories(o.out);
  // Debian's LibTorch starts with one intra-op thread: use every core unless told otherwise.
  SetTorchThreads(o.threads > 0
                      ? o.threads
                      : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  TuneAllocatorForTraining();
  torch::nn::Module& net = model.module();
  torch::optim::AdamW opt(
      {torch::optim::OptimizerParamGroup(
           model.EncoderParameters(),
           std::make_unique<torch::optim::AdamWOptions>(o.lr * o.encoder_lr_scale)),
       torch::optim::OptimizerParamGroup(model.OtherParameters(),
                                         std::make_unique<torch::optim::AdamWOptions>(o.lr))},
      torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  for (auto& g : opt.param_groups())
    static_cast<torch::optim::AdamWOptions&>(g.options()).weight_decay(o.weight_decay);

  TrainSummary s;
  int start_epoch = 0;
  const fs::path ckpt = o.out / "checkpoint.pt";
  Json state = Json::object();
  const Json run_key = ResumeKey(model.Config(), o.ToJson(), o.data);
  if (!o.resume && fs::exists(ckpt))
    throw UsageError(o.out.string() + " holds a run (checkpoint.pt): pass --resume to continue " +
                     "it, or choose another --out (or remove " + ckpt.string() + ")");
  if (o.resume && !fs::exists(ckpt))
    std::fprintf(stderr, "--resume: no %s, starting a new run\n", ckpt.string().c_str());
  if (o.resume && fs::exists(ckpt)) {
    torch::serialize::InputArchive ar;
    c10::IValue meta;
    try {
      ar.load_from(ckpt.string());
      ar.read("meta", meta);
    } catch (const c10::Error&) {
      throw FormatError(ckpt.string(), "",
                        "not a complete training checkpoint (truncated?); remove it to start "
                        "the run again");
    }
    state = Json::parse(meta.toStringRef());
    // The options are compared before any tensor is loaded: Module::load would put tensors of
    // another model's shapes in place without a word. Checkpoints written before the key was
    // stored in them compare with the config.json the run wrote when it started (same content).
    Json before = state.value("run", Json());
    if (before.is_null() && fs::exists(o.out / "config.json")) {
      JsonIn in((o.out / "config.json").string());
      const Json c = in.Parse(ReadFile(o.out / "config.json"));
      before = ResumeKey(c.value("model", Json()), c.value("train", Json()),
                         c.value("data", Json::object()));
    }
    if (!before.is_null()) {
      const std::string diff = ResumeMismatch(before, run_key, model);
      if (!diff.empty())
        throw UsageError("--resume: " + ckpt.string() +
                         " was trained with other options; run the same command, or start a " +
                         "new run in another --out:" + diff);
    }
    try {
      net.load(ar);
      torch::serialize::InputArchive oar;
      ar.read("optimizer", oar);
      opt.load(oar);
    } catch (const c10::Error&) {
      throw FormatError(ckpt.string(), "", "its weights or optimiser state do not load");
    }
    // LibTorch's default generator (3D masking, dropout) continues where it stopped.
    torch::Tensor rng_state;
    if (ar.try_read("torch_rng", rng_state)) {
      at::Generator gen = at::detail::getDefaultCPUGenerator();  // a handle on the global one
      std::lock_guard<std::mutex> lock(gen.mutex());
      gen.set_state(rng_state);
    }
    const int epochs_before = state.value("epochs", 0);
    if (epochs_before > 0 && epochs_before != o.epochs)
      std::fprintf(stderr,
                   "--resume: %d epochs instead of %d; the learning rate now drops after epoch "
                   "%d\n",
                   o.epochs, epochs_before, static_cast<int>(std::ceil(o.decay_at * o.epochs)));
    start_epoch = state.value("epoch", 0);
    s.best_val_acc30 = state.value("best_val_acc30", -1.0);
    s.best_epoch = state.value("best_epoch", -1);
  }
  WriteFileAtomic(o.out / "config.json",
                  Json({{"model", model.Config()},
                        {"train", o.ToJson()},
                        {"data", o.data},
                        {"train_list", {{"name", train.list().name}, {"pairs", train.size()}}},
                        {"val_list", {{"name", val.list().name}, {"pairs", val.size()}}}})
                          .dump(2) +
                      "\n");
  std::ofstream log(o.out / "train.log", std::ios::app);
  if (start_epoch == 0) {
    const double floor = Acc30(nullptr, val, o.val_pairs, o.batch_size);
    log << "validation floor: identity val_acc30 " << floor << "\n";
    std::fprintf(stderr, "validation floor: the identity rotation has Acc@30 %.1f%%\n", floor);
  }
  const bool tty = ::isatty(2);
  const auto t0 = std::chrono::steady_clock::now();
  auto hours = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 3600;
  };
  const int decay_epoch = static_cast<int>(std::ceil(o.decay_at * o.epochs));
  for (int epoch = start_epoch; epoch < o.epochs; ++epoch) {
    const double lr_scale = epoch >= decay_epoch ? 0.1 : 1.0;
    opt.param_groups()[0].options().set_lr(o.lr * o.encoder_lr_scale * lr_scale);
    opt.param_groups()[1].options().set_lr(o.lr * lr_scale);
    const auto order = train.Order(epoch);
    const size_t steps = o.steps_per_epoch > 0 ? static_cast<size_t>(o.steps_per_epoch)
                                               : (order.size() + o.batch_size - 1) / o.batch_size;
    auto batch_at = [&](size_t step) {
      std::vector<size_t> idx;
      for (int k = 0; k < o.batch_size; ++k)
        idx.push_back(order[(step * o.batch_size + k) % order.size()]);
      return idx;
    };
    // The next batch is made while the current one trains.
    std::future<Batch> next =
        std::async(std::launch::async, [&] { return train.Make(batch_at(0), epoch); });
    double loss_sum = 0;
    net.train();
    for (size_t step = 0; step < steps; ++step) {
      if (StopRequested()) break;
      Batch b = next.get();
      b.step = static_cast<int64_t>(epoch * steps + step);
      if (step + 1 < steps)
        next = std::async(std::launch::async,
                          [&, step] { return train.Make(batch_at(step + 1), epoch); });
      opt.zero_grad();
      torch::Tensor loss = model.Loss(b);
      loss.backward();
      opt.step();
      const double l = loss.item<double>();
      loss_sum += l;
      if (tty) {
        std::fprintf(stderr, "\repoch %d/%d step %zu/%zu loss %.4f (mean %.4f) %.2f h   ",
                     epoch + 1, o.epochs, step + 1, steps, l, loss_sum / (step + 1), hours());
      }
      if ((step + 1) % 20 == 0 || step + 1 == steps) {
        log << "epoch " << epoch + 1 << " step " << step + 1 << "/" << steps << " loss "
            << loss_sum / (step + 1) << " lr " << o.lr * lr_scale << " hours " << hours() << "\n";
        log.flush();
        if (!tty)
          std::fprintf(stderr, "epoch %d/%d step %zu/%zu mean loss %.4f %.2f h\n", epoch + 1,
                       o.epochs, step + 1, steps, loss_sum / (step + 1), hours());
      }
      if (o.max_hours > 0 && hours() > o.max_hours) break;
    }
    if (StopRequested()) {
      // Ctrl-C or SIGTERM: the epoch is given up, so checkpoint.pt and weights.pt stay those of
      // the last whole epoch (--resume continues at an epoch start, as if this one never began).
      log << "interrupted in epoch " << epoch + 1 << "; --resume starts it again\n";
      s.interrupted = true;
      break;
    }
    const double acc = Acc30(&model, val, o.val_pairs, o.batch_size);
    const bool best = acc > s.best_val_acc30;
    if (best) {
      s.best_val_acc30 = acc;
      s.best_epoch = epoch + 1;
      SaveWeights(net, o.out / "weights.pt", true);
    }
    if (o.keep_epochs)
      SaveWeights(net, o.out / ("epoch-" + std::to_string(epoch + 1) + ".pt"), true);
    s.epochs_done = epoch + 1;
    log << "epoch " << epoch + 1 << " val_acc30 " << acc << (best ? " (best)" : "") << "\n";
    const std::map<std::string, double> stats = model.TakeValidationStats();
    if (!stats.empty()) {
      log << "epoch " << epoch + 1 << " val_stats";
      std::string line;
      for (const auto& [k, v] : stats) {
        log << " " << k << " " << v;
        line += " " + k + " " + std::to_string(v);
      }
      log << "\n";
      std::fprintf(stderr, "validation figures:%s\n", line.c_str());
    }
    log.flush();
    std::fprintf(stderr, "%sepoch %d/%d: mean loss %.4f, validation Acc@30 %.1f%%%s\n",
                 tty ? "\n" : "", epoch + 1, o.epochs, loss_sum / steps, acc,
                 best ? " (best so far)" : "");
    torch::serialize::OutputArchive ar;
    net.save(ar);
    torch::serialize::OutputArchive oar;
    opt.save(oar);
    ar.write("optimizer", oar);
    {
      at::Generator gen = at::detail::getDefaultCPUGenerator();
      std::lock_guard<std::mutex> lock(gen.mutex());
      ar.write("torch_rng", gen.get_state());
    }
    ar.write("meta", c10::IValue(Json({{"run", run_key},
                                       {"epochs", o.epochs},
                                       {"epoch", epoch + 1},
                                       {"best_val_acc30", s.best_val_acc30},
                                       {"best_epoch", s.best_epoch}})
                                     .dump()));
    ar.save_to(ckpt.string() + ".tmp");
    fs::rename(ckpt.string() + ".tmp", ckpt);
    if (o.max_hours > 0 && hours() > o.max_hours) break;
  }
  return s;
}

}  // namespace grop::learn
