// The method interface: every method, built-in or plugin, runs through this.
//
// A method receives a pair: the two crops as PROTOCOL.md makes them (crop.h; 256 x 256 RGB by
// default) with each crop's intrinsics, and, only when it asks for them, the full images, boxes
// and full-image intrinsics; only when it asks (MethodInfo::wants_depth, wants_masks), each view's
// depth crop and object-mask crop (docs/depth.md). It never receives the ground truth. It returns
// the relative rotation R = R_query * R_reference^T ("query from reference", rotation.h), a score
// and a status.
//
// Threading: the runner creates one Method instance per worker thread, and calls Predict on an
// instance from one thread at a time, so a method needs no locking of its own state. A method
// whose MethodInfo says `internally_parallel` gets one instance and one pair at a time, and may
// use all threads itself (no oversubscription).
//
// Determinism: a method that draws random numbers seeds them from the run's seed and the pair id
// (random.h: Rng(options seed, pair_id)), never from time or thread.
#pragma once

#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "grop/crop.h"
#include "grop/json_fields.h"
#include "grop/results.h"
#include "grop/rotation.h"

namespace grop {

struct ViewInput {
  cv::Mat crop;                    // size x size, CV_8UC3, RGB order, zero padding outside the box
  Mat3 K_crop = Mat3::Identity();  // intrinsics of the crop (CropTransform::CropK)
  // Filled only when MethodInfo::wants_full_images:
  cv::Mat image;              // the full image, CV_8UC3, RGB (after the list's in-plane rotation)
  Box bbox;                   // the cropped box in the full image (edge coordinates)
  Mat3 K = Mat3::Identity();  // full-image intrinsics
  // Filled only when MethodInfo::wants_depth and the list names the view's depth (else empty):
  // size x size CV_32FC1, camera z in metres (not the distance along the ray), 0 = no surface or
  // padding; the same box, in-plane rotation and resize as `crop`, sampled at the nearest source
  // pixel, so K_crop projects it (a crop pixel (u, v) with depth z is the camera-frame point
  // z * K_crop^-1 (u, v, 1)).
  cv::Mat depth;
  // Filled only when MethodInfo::wants_masks and the view names a mask (else empty): size x size
  // CV_8UC1, 255 = object, cropped as `depth`.
  cv::Mat mask;
};

struct PairInput {
  std::string pair_id;
  ViewInput reference, query;
};

struct Prediction {
  Mat3 R = Mat3::Identity();  // query from reference
  double score = std::numeric_limits<double>::quiet_NaN();
  Status status = Status::kOk;  // kFallback: gave up and returned a default; kError: failed
  std::string message;          // why, for fallback and error
};

// One declared option of a method.
struct OptionSpec {
  enum class Type { kInt, kDouble, kBool, kString };
  std::string name;
  Type type = Type::kString;
  Json default_value;                // of the declared type
  std::string help;                  // one line, with units
  std::vector<std::string> choices;  // kString only: the allowed values (empty = any)
  double min = -std::numeric_limits<double>::infinity();  // kInt and kDouble: allowed range
  double max = std::numeric_limits<double>::infinity();
  // false: the option changes only speed or memory, never a result (LibTorch's thread count: the
  // methods are deterministic whatever it is), so `grop run --resume` may continue a results file
  // with another value of it. Provenance records it all the same.
  bool affects_results = true;

  // Constructors that say what they declare:
  //   OptionSpec::Int("features", 2000, "keypoints per image", 8, 100000)
  static OptionSpec Int(std::string name, int64_t def, std::string help,
                        double min = -std::numeric_limits<double>::infinity(),
                        double max = std::numeric_limits<double>::infinity());
  static OptionSpec Double(std::string name, double def, std::string help,
                           double min = -std::numeric_limits<double>::infinity(),
                           double max = std::numeric_limits<double>::infinity());
  static OptionSpec Bool(std::string name, bool def, std::string help);
  static OptionSpec String(std::string name, std::string def, std::string help,
                           std::vector<std::string> choices = {});
};

// Checked option values: every declared option has a value (its default unless set).
class Options {
 public:
  Options() = default;
  // Starts from the defaults of `specs`; Set/Merge then check every key and value and throw
  // UsageError naming the method, the key and the problem (unknown key, wrong type, out of range,
  // not one of the choices).
  Options(std::string method, std::vector<OptionSpec> specs);
  // "key=value" from --set; the value is parsed by the option's type.
  void SetFromString(const std::string& key_equals_value);
  void Set(const std::string& key, const Json& value);
  // Every key of a JSON object (an options file).
  void Merge(const Json& object);

  int64_t Int(const std::string& key) const;
  double Double(const std::string& key) const;
  bool Bool(const std::string& key) const;
  std::string String(const std::string& key) const;
  // All values, for provenance: {"key": value, ...}.
  const Json& Values() const { return values_; }
  const std::vector<OptionSpec>& Specs() const { return specs_; }

 private:
  const OptionSpec& Spec(const std::string& key) const;
  std::string method_;
  std::vector<OptionSpec> specs_;
  Json values_ = Json::object();
};

struct MethodInfo {
  std::string name;         // as given to --method
  std::string description;  // one line
  std::vector<OptionSpec> options;
  bool internally_parallel = false;  // see the threading note above
  bool wants_full_images = false;
  // The depth crops (ViewInput::depth): read and cropped only for a method that sets it, so that
  // the others pay nothing. A pair whose list names no depth still reaches the method, with
  // `depth` empty (the method decides: ZSP falls back).
  bool wants_depth = false;
  // The object-mask crops (ViewInput::mask), from the views' `mask` files where the list has them.
  bool wants_masks = false;
  // A bool option that turns both on per run ("" = none): `exec`'s `depth`, so that an external
  // process is sent depth only when it asks (WantsDepth, method_registry.h).
  std::string depth_option;
  // The crop side the method wants, as an option name to read it from ("" = 256 fixed).
  std::string crop_size_option;
  // Files its results depend on beyond its options, resolved from them: {name, path} (a learned
  // method's weights, which the default path names whatever file is there now). The runner
  // records each one's sha256 in the provenance, and `grop run --resume` and `grop merge` refuse
  // to join results made with other contents. Unset: none.
  std::function<std::vector<std::pair<std::string, std::string>>(const Options&)> input_files;
};

// What the runner tells an instance about the run, once, before its first pair. Methods that need
// none of it ignore it (the default Begin does nothing).
struct RunContext {
  std::filesystem::path results;  // the results CSV being written ("" outside a run)
  int worker = 0;                 // this instance's worker index, 0-based
  int workers = 1;                // number of instances in the run
  double time_limit_s = 0.0;      // per-pair time limit, seconds (0 = none)
};

// Thrown by a method when going on is pointless (a plugin that cannot start, a model file that
// is missing): the runner stops the whole run with this message instead of writing an error row,
// so the pair is retried by `grop run --resume` once the cause is fixed.
class MethodFatalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown by a method's Begin or Predict when it gave up a blocking wait (a plugin that is starting
// or computing) because a stop was requested (StopRequested(), runner.h: Ctrl-C or SIGTERM): the
// runner writes no row for the pair, so `grop run --resume` runs it again, and ends the run as
// interrupted rather than failed.
class RunInterrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Method {
 public:
  virtual ~Method() = default;
  virtual void Begin(const RunContext& /*context*/) {}
  // Must not throw for ordinary failures (return status kError or kFallback with a message);
  // an exception is still caught by the runner and recorded as an error row.
  virtual Prediction Predict(const PairInput& pair) = 0;
};

using MethodFactory = std::function<std::unique_ptr<Method>(const Options&)>;

}  // namespace grop
