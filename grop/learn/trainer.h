// The training stack shared by every learned method (`grop train --method ours|relpose|regress`):
// AdamW with a lower learning rate on the encoder, a step decay, validation on held-out training
// objects with best-checkpoint selection, resume, a progress line, and a log file.
//
// Output folder:
//   config.json      the model configuration, training options, the data's provenance ("data":
//                    source list and its sha256, split, seed, augmentation) and the lists' sizes
//   checkpoint.pt    the latest state (model, optimiser, epoch), for --resume
//   weights.pt       the weights of the best validation epoch, stored as float16
//   train.log        one line per logged step and per validation
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "grop/json_fields.h"
#include "grop/learn/data.h"
#include "grop/learn/weights_file.h"
#include "grop/method.h"

namespace grop::learn {

// What the trainer needs from a method.
class LearnedModel {
 public:
  virtual ~LearnedModel() = default;
  virtual torch::nn::Module& module() = 0;
  // Parameters trained at lr * encoder_lr_scale (the paper: 0.1x on the encoder).
  virtual std::vector<torch::Tensor> EncoderParameters() = 0;
  virtual std::vector<torch::Tensor> OtherParameters() = 0;
  // The training loss of a batch (module in train mode).
  virtual torch::Tensor Loss(const Batch& batch) = 0;
  // Predicted rotations (query from reference) for a batch (module in eval mode, no grad).
  virtual std::vector<Mat3> Predict(const Batch& batch) = 0;
  // Figures a model gathers while it predicts for validation (name -> mean over the pairs since
  // the last call), logged beside validation Acc@30 and then reset; none by default.
  virtual std::map<std::string, double> TakeValidationStats() { return {}; }
  virtual Json Config() const = 0;  // written to config.json and beside the weights
  // `config` (a Config() of this model's kind, possibly written by an older GROP) as this model
  // reads it, written back: keys it predates get their defaults, which are what it ran with.
  // Throws when it does not read. --resume compares the checkpoint's with Config() through it.
  virtual Json ReadBack(const Json& config) const = 0;
  virtual int InputSize() const = 0;  // side of the encoder's input tensors, px
};

struct TrainOptions {
  int epochs = 25;
  int batch_size = 16;
  int steps_per_epoch = 0;  // 0: one pass over the training list
  double lr = 1e-4;
  double encoder_lr_scale = 0.1;
  double weight_decay = 0.01;
  double decay_at = 0.8;  // x0.1 after this fraction of the epochs (paper: 20 of 25)
  int val_pairs = 256;    // validation pairs evaluated per epoch (first N in list order)
  int threads = 0;        // LibTorch threads (0: all cores)
  double max_hours = 0;   // stop after this wall time (0: no limit); the best weights stay
  bool resume = false;
  // Also write each epoch's weights as OUT/epoch-N.pt (weights.pt's format; config.json beside
  // serves them all), so that epochs can be compared on other lists than the validation one.
  // Output only: not part of what --resume compares.
  bool keep_epochs = false;
  std::filesystem::path out;
  // Where the data came from (the caller's: list path and sha256, held-out objects, seed,
  // augmentation), written into config.json as "data".
  Json data = Json::object();
  Json ToJson() const;
};

struct TrainSummary {
  int epochs_done = 0;
  double best_val_acc30 = -1;
  int best_epoch = -1;
  bool interrupted = false;  // stopped by a stop request (runner.h) before o.epochs
};

TrainSummary Train(LearnedModel& model, PairData& train, PairData& val, const TrainOptions& o);

// The `weights`, `checkpoint` and `threads` options every learned method declares (read back
// with WeightsPath, LocateWeights and SetMethodThreads).
OptionSpec WeightsOptionSpec();
OptionSpec CheckpointOptionSpec();
OptionSpec ThreadsOptionSpec();

// The weights file a learned method's options name: `checkpoint` (a training's checkpoint.pt, to
// evaluate its last epoch rather than its best) or `weights` (weights.pt); "" when neither is
// set (the shipped weights). Both set is a usage error.
std::string WeightsPath(const std::string& method, const Options& o);

// The LibTorch thread count of a learned method's `threads` option (0: every core), set and
// returned. Debian's LibTorch starts with one intra-op thread.
int SetMethodThreads(int64_t threads_option);

// Weights as float16 (or float32) tensors by parameter/buffer name, loaded back as float32.
// LoadWeights also reads a training's checkpoint.pt (float32, one archive per submodule).
void SaveWeights(torch::nn::Module& m, const std::filesystem::path& path, bool half);
void LoadWeights(torch::nn::Module& m, const std::filesystem::path& path);

}  // namespace grop::learn
