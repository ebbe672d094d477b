// The Python module's C++ half, `grop._grop` (python/grop/__init__.py is the package; what each
// name does: docs/python.md). Every figure, crop and file it hands to Python comes from GROP's own
// C++ code path: pair lists from ReadPairList, crops from MakeViewInput (what the runner gives a
// method), predictions through PredictRow (the runner's isolation), rows through ResultsAppender
// with RunProvenance, scores from EvaluateResultsFile and Evaluate (`grop eval`). Nothing here
// reimplements them.
//
// Errors: grop::UsageError, FormatError and IoError become grop.UsageError, grop.FormatError and
// grop.IoError, with what() as the message: the line `grop` prints after "grop: error: ". Every
// other std::exception from GROP becomes grop.Error (their base).
//
// The GIL is released while images are decoded and cropped, so DataLoader threads and workers
// overlap; nothing here holds Python objects in that time.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app/builtin_methods.h"
#include "grop/allocator.h"
#include "grop/error.h"
#include "grop/eval.h"
#include "grop/files.h"
#include "grop/method_registry.h"
#include "grop/pair_list.h"
#include "grop/results.h"
#include "grop/rotation.h"
#include "grop/runner.h"
#include "grop/version.h"
#include "grop/view_loader.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace grop::python {

namespace {

// ---------------------------------------------------------------------------------------------
// Conversions

py::object JsonToPy(const Json& j) {
  // Leaked on purpose: a static py::object would be released after the interpreter is gone.
  static const auto* loads = new py::object(py::module_::import("json").attr("loads"));
  return (*loads)(j.dump(-1, ' ', false, Json::error_handler_t::replace));
}

Json PyToJson(const py::handle& o) {
  static const auto* dumps = new py::object(py::module_::import("json").attr("dumps"));
  return Json::parse((*dumps)(o, py::arg("allow_nan") = false).cast<std::string>());
}

// A cv::Mat as a NumPy array that shares its pixels (the array keeps the Mat alive).
py::array MatToArray(const cv::Mat& m) {
  if (m.empty()) throw std::invalid_argument("empty image");
  if (m.depth() != CV_8U) throw std::invalid_argument("only 8-bit images are handed to Python");
  cv::Mat c = m.isContinuous() ? m : m.clone();
  auto* owner = new cv::Mat(c);
  py::capsule free_when_done(owner, [](void* p) { delete static_cast<cv::Mat*>(p); });
  const auto ch = static_cast<py::ssize_t>(c.channels());
  const auto rows = static_cast<py::ssize_t>(c.rows), cols = static_cast<py::ssize_t>(c.cols);
  if (ch == 1)
    return py::array_t<uint8_t>({rows, cols}, {cols, py::ssize_t{1}}, owner->data, free_when_done);
  return py::array_t<uint8_t>({rows, cols, ch}, {cols * ch, ch, py::ssize_t{1}}, owner->data,
                              free_when_done);
}

py::array BoolMaskToArray(const cv::Mat& m) {
  py::array_t<bool> out({static_cast<py::ssize_t>(m.rows), static_cast<py::ssize_t>(m.cols)});
  auto v = out.mutable_unchecked<2>();
  for (int y = 0; y < m.rows; ++y) {
    const uint8_t* row = m.ptr<uint8_t>(y);
    for (int x = 0; x < m.cols; ++x) v(y, x) = row[x] != 0;
  }
  return out;
}

Mat3 ToMat3(const py::handle& o, const std::string& what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
  } catch (const py::error_already_set&) {
  }
  if (!a || a.size() != 9 || !(a.ndim() == 2 || a.ndim() == 1))
    throw py::value_error(what + " must be a 3x3 matrix or 9 numbers, row-major");
  const double* d = a.data();
  return Mat3FromRowMajor(d);
}

std::string BoxRepr(const Box& b) {
  std::ostringstream s;
  s << "Box(x=" << b.x << ", y=" << b.y << ", w=" << b.w << ", h=" << b.h << ")";
  return s.str();
}

std::string Quoted(const std::string& s) {
  return py::repr(py::str(s)).cast<std::string>();
}

// ---------------------------------------------------------------------------------------------
// Pair lists

// A list as read from its file, shared by the objects that point into it (pairs, samples).
struct List {
  PairList list;
  fs::path root;  // DatasetRoot(list)
};
using ListPtr = std::shared_ptr<const List>;

ListPtr LoadList(const fs::path& path) {
  auto l = std::make_shared<List>();
  l->list = ReadPairList(path);
  l->root = DatasetRoot(l->list);
  return l;
}

size_t IndexOf(const List& l, const py::handle& key) {
  if (py::isinstance<py::str>(key)) {
    const std::string id = key.cast<std::string>();
    const int i = l.list.IndexOf(id);
    if (i < 0)
      throw py::key_error("pair \"" + id + "\" is not in pair list \"" + l.list.name + "\"");
    return static_cast<size_t>(i);
  }
  if (py::isinstance<Pair>(key)) return IndexOf(l, py::str(key.cast<const Pair&>().id));
  const auto n = static_cast<py::ssize_t>(l.list.pairs.size());
  py::ssize_t i = key.cast<py::ssize_t>();
  if (i < 0) i += n;
  if (i < 0 || i >= n) throw py::index_error("pair index out of range");
  return static_cast<size_t>(i);
}

// ---------------------------------------------------------------------------------------------
// Samples: what a method receives for a pair, plus what it never receives (truth, masks).

struct SampleOptions {
  int crop_size = 256;
  bool full_images = false;
  bool masks = false;
};

// The object mask of a view cropped as its image is (bool, crop_size x crop_size), or empty when
// the view has none: view.extra["mask"] (a PNG, relative to the dataset root), else the alpha
// channel of an RGBA image (alpha > 0, as training reads it: grop/learn/data.cc). It is turned
// by the view's inplane_deg with nearest sampling, then cropped by CropImage (the crop's own
// code, bilinear with its anti-aliasing and zero padding) and thresholded at half.
cv::Mat CropMask(const fs::path& root, const PairView& v, const CropTransform& t) {
  cv::Mat m;
  if (auto it = v.extra.find("mask"); it != v.extra.end() && it->is_string()) {
    const fs::path p = fs::path(it->get<std::string>()).is_absolute()
                           ? fs::path(it->get<std::string>())
                           : root / it->get<std::string>();
    m = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    if (m.empty()) throw IoError(p.string() + ": missing or unreadable mask");
  } else {
    const fs::path p = fs::path(v.image).is_absolute() ? fs::path(v.image) : root / v.image;
    cv::Mat raw = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
    if (raw.empty()) throw IoError(p.string() + ": missing or not a readable image");
    if (raw.channels() != 4) return {};
    if (raw.depth() == CV_16U) raw.convertTo(raw, CV_8U, 1.0 / 257.0);
    cv::extractChannel(raw, m, 3);
  }
  m = m > 0;
  if (v.inplane_deg != 0) m = RotateInplane(m, v.K, v.inplane_deg, cv::INTER_NEAREST);
  cv::Mat c = CropImage(m, t);
  return c >= 128;
}

struct View {
  ViewInput input;  // exactly what MakeViewInput gave (the method's ViewInput)
  Box bbox;         // the cropped box, always (input.bbox only with full images)
  Mat3 K;           // full-image intrinsics, always
  cv::Mat mask;     // CV_8U 0/255, empty when not asked for or absent
};

struct Sample {
  ListPtr list;
  size_t index = 0;
  SampleOptions options;
  PairInput input;  // what a method's Predict receives
  View reference, query;
};

View LoadView(const fs::path& root, const PairView& v, const SampleOptions& o) {
  View out;
  out.input = MakeViewInput(root, v, o.crop_size, o.full_images);
  out.bbox = v.bbox;
  out.K = v.K;
  if (o.masks) out.mask = CropMask(root, v, CropTransform::FromBox(v.bbox, o.crop_size));
  return out;
}

std::shared_ptr<Sample> LoadSample(const ListPtr& list, size_t index, const SampleOptions& o) {
  if (o.crop_size < 8 || o.crop_size > 4096)
    throw UsageError("crop_size must be in [8, 4096], got " + std::to_string(o.crop_size));
  auto s = std::make_shared<Sample>();
  s->list = list;
  s->index = index;
  s->options = o;
  const Pair& p = list->list.pairs[index];
  {
    py::gil_scoped_release release;
    static const bool tuned = TuneAllocatorForThroughput();  // as the runner does, once
    (void)tuned;
    try {
      s->reference = LoadView(list->root, p.reference, o);
      s->query = LoadView(list->root, p.query, o);
    } catch (const IoError& e) {
      // As `grop run` reports an input it cannot load.
      throw IoError("pair \"" + p.id + "\": " + e.what());
    }
  }
  s->input.pair_id = p.id;
  s->input.reference = s->reference.input;
  s->input.query = s->query.input;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Methods

struct PyMethod {
  std::shared_ptr<MethodRegistry> registry;
  std::string name;
  Options options;
  MethodInfo info;
  std::unique_ptr<Method> instance;  // made on first use
  bool begun = false;
  // A Method instance takes one pair at a time (method.h); Python threads may share a PyMethod.
  std::mutex mu;
  int crop_size = 256;
};

std::shared_ptr<MethodRegistry> Registry() {
  static std::shared_ptr<MethodRegistry> r = [] {
    auto reg = std::make_shared<MethodRegistry>();
    RegisterBuiltinMethods(*reg);
    return reg;
  }();
  return r;
}

Options MakeMethodOptions(const MethodRegistry& reg, const std::string& name,
                          const std::vector<std::string>& sets, const py::object& options_file,
                          const py::dict& kwargs) {
  std::optional<Json> file;
  if (!options_file.is_none()) {
    const fs::path path = options_file.cast<fs::path>();
    JsonIn in(path.string());
    file = in.Parse(ReadFile(path));
    if (!file->is_object()) throw UsageError(path.string() + ": expected one JSON object");
  }
  std::vector<std::string> all = sets;
  std::vector<std::pair<std::string, Json>> typed;
  for (auto [k, v] : kwargs) {
    const std::string key = k.cast<std::string>();
    if (py::isinstance<py::str>(v))
      all.push_back(key + "=" + v.cast<std::string>());  // parsed as --set parses it
    else
      typed.emplace_back(key, PyToJson(v));
  }
  Options o = reg.MakeOptions(name, all, file ? &*file : nullptr);
  for (const auto& [k, v] : typed) o.Set(k, v);
  return o;
}

ResultRow Predict(PyMethod& m, const Sample& s, double time_limit_s) {
  if (s.options.crop_size != m.crop_size)
    throw UsageError(
        "method '" + m.name + "' takes " + std::to_string(m.crop_size) +
        " px crops; this sample was loaded with crop_size=" + std::to_string(s.options.crop_size) +
        " (load it with pairs.sample(key, method=...))");
  if (m.info.wants_full_images && !s.options.full_images)
    throw UsageError("method '" + m.name +
                     "' wants the full images; load the sample with full_images=True (or "
                     "pairs.sample(key, method=...))");
  py::gil_scoped_release release;
  std::lock_guard lock(m.mu);
  if (!m.instance) m.instance = m.registry->Create(m.name, m.options);
  if (!m.begun) {
    RunContext ctx;
    ctx.time_limit_s = time_limit_s;
    m.instance->Begin(ctx);
    m.begun = true;
  }
  return PredictRow(*m.instance, s.input, time_limit_s);
}

// ---------------------------------------------------------------------------------------------
// Results rows, in Python a grop.Prediction

ResultRow MakeRow(const std::string& pair_id, const py::object& R, const py::object& score,
                  const std::string& status, const std::string& message, const py::object& time_s) {
  ResultRow r;
  r.pair_id = pair_id;
  if (!R.is_none()) r.R = ToMat3(R, "R");
  r.score = score.is_none() ? std::nan("") : score.cast<double>();
  r.time_s = time_s.is_none() ? std::nan("") : time_s.cast<double>();
  if (status == "ok")
    r.status = Status::kOk;
  else if (status == "fallback")
    r.status = Status::kFallback;
  else if (status == "error")
    r.status = Status::kError;
  else
    throw py::value_error("status \"" + status + "\" is not one of ok, fallback, error");
  r.message = message;
  return r;
}

py::object OptDouble(double v) {
  return std::isnan(v) ? py::none() : py::cast(v);
}

// What `grop eval` would read back for `row` written as line `line` of `file`: the row formatted
// by the results writer and parsed by the results reader, so that an R that is not a rotation
// gets the reader's R_problem. Throws the reader's FormatError for a field it refuses.
ResultRow RoundTrip(const ResultRow& row, const std::string& file, int line) {
  ResultsFile f = ParseResults(std::string(kResultsHeader) + "\n" + FormatResultRow(row), file);
  ResultRow out = f.rows.at(0);
  out.line = line;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Results writer: rows from a Python method, in GROP's format, with a run's provenance.

// The checks of a row before it is written (Check below).
struct RowChecker {
  RowChecker(ListPtr l, fs::path p, int shard_index, int shard_count)
      : list(std::move(l)), path(std::move(p)) {
    if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
      throw UsageError("--shard I/N needs N >= 1 and 0 <= I < N, got " +
                       std::to_string(shard_index) + "/" + std::to_string(shard_count));
    for (size_t i = static_cast<size_t>(shard_index); i < list->list.pairs.size();
         i += static_cast<size_t>(shard_count))
      in_shard.insert(list->list.pairs[i].id);
  }

  // Checks a row as it would be written as line `line`: the pair in the list (and in the
  // shard), not written before, an R that is a rotation unless the status is error. Throws the
  // FormatError `grop eval` would give for the row once written (naming the file, the line, the
  // column), or the reader's own for a field it refuses.
  void Check(const ResultRow& row, int line, const std::map<std::string, int>& done) const {
    const std::string file = path.string();
    const std::string where = "line " + std::to_string(line) + ", column pair_id";
    if (list->list.IndexOf(row.pair_id) < 0)
      throw FormatError(
          file, where,
          "pair \"" + row.pair_id + "\" is not in pair list \"" + list->list.name + "\"");
    if (!in_shard.count(row.pair_id))
      throw FormatError(file, where,
                        "pair \"" + row.pair_id + "\" is not in this shard of the pair list");
    if (auto it = done.find(row.pair_id); it != done.end())
      throw FormatError(file, where,
                        "pair \"" + row.pair_id + "\" appears twice (also line " +
                            std::to_string(it->second) + ")");
    const ResultRow back = RoundTrip(row, file, line);
    if (row.status != Status::kError && !back.R)
      throw FormatError(file, "line " + std::to_string(line) + ", column R",
                        back.R_problem + " (write status=\"error\" for a pair without an answer)");
  }

  void CheckAll(const std::vector<ResultRow>& rows) const {
    std::map<std::string, int> done;
    int line = 2;
    for (const ResultRow& r : rows) {
      Check(r, line, done);
      done.emplace(r.pair_id, line++);
    }
  }

  ListPtr list;
  fs::path path;
  std::set<std::string> in_shard;
};

class ResultsWriter {
 public:
  ResultsWriter(ListPtr list, fs::path path, std::string method, const py::object& options,
                int shard_index, int shard_count, std::string source)
      : list_(list), path_(path), checker_(list, path, shard_index, shard_count) {
    if (method.empty()) throw UsageError("ResultsWriter: the method needs a name");
    shard_index_ = shard_index;
    shard_count_ = shard_count;
    // The options as a method's: each one a declared option whose default is the value given, so
    // that the provenance records them as the runner does.
    const Json values = options.is_none() ? Json::object() : PyToJson(options);
    if (!values.is_object()) throw UsageError("ResultsWriter: options must be a dict");
    std::vector<OptionSpec> specs;
    for (const auto& [k, v] : values.items()) {
      OptionSpec s;
      s.name = k;
      s.default_value = v;
      s.type = v.is_boolean()          ? OptionSpec::Type::kBool
               : v.is_number_integer() ? OptionSpec::Type::kInt
               : v.is_number()         ? OptionSpec::Type::kDouble
                                       : OptionSpec::Type::kString;
      if (s.type == OptionSpec::Type::kString && !v.is_string()) s.default_value = v.dump();
      specs.push_back(std::move(s));
    }
    method_.info.name = method;
    method_.options = Options(method, specs);
    method_.source = std::move(source);
    // One writer per output, as grop run: held until the writer is closed or destroyed.
    lock_.emplace(OutputLock::Acquire(path_));
    std::error_code ec;
    if (fs::exists(path_, ec) && fs::file_size(path_, ec) > 0)
      throw UsageError(path_.string() + " already exists; remove it first");
    prov_ = RunProvenance(list_->list, method_, shard_index_, shard_count_, path_);
    const Json build = BuildAndMachineInfo();
    for (const auto& [k, v] : build.items()) prov_[k] = v;
    prov_["threads"] = 1;
    start_ = UtcTimestamp();
    prov_["start_time"] = start_;
    if (!path_.parent_path().empty()) fs::create_directories(path_.parent_path(), ec);
    appender_ = std::make_unique<ResultsAppender>(path_);
    WriteProvenance("running");
  }

  ~ResultsWriter() {
    if (appender_) {
      try {
        Finish("interrupted");
      } catch (...) {
      }
    }
  }

  void Write(const ResultRow& row) {
    if (!appender_) throw UsageError(path_.string() + ": the writer is closed");
    const int line = static_cast<int>(done_.size()) + 2;
    checker_.Check(row, line, done_);
    appender_->Append(row);
    done_.emplace(row.pair_id, line);
    ++counts_[static_cast<int>(row.status)];
  }

  void Close() { Finish("complete"); }
  void Abort() { Finish("interrupted"); }

  size_t Rows() const { return done_.size(); }
  const fs::path& Path() const { return path_; }
  bool Closed() const { return !appender_; }
  std::string Repr() const {
    return "ResultsWriter(" + Quoted(path_.string()) + ", method=" + Quoted(method_.info.name) +
           ", rows=" + std::to_string(done_.size()) + (appender_ ? "" : ", closed") + ")";
  }

 private:
  void Finish(const std::string& status) {
    if (!appender_) return;
    auto a = std::move(appender_);
    a->Close();
    WriteProvenance(status);
    lock_.reset();  // the output is whole: another writer may take it
  }

  void WriteProvenance(const std::string& status) {
    Json session = {{"start_time", start_},
                    {"end_time", status == "running" ? Json() : Json(UtcTimestamp())},
                    {"status", status},
                    {"threads", 1},
                    {"resumed", false},
                    {"writer", "grop.ResultsWriter (Python)"},
                    {"rows_written", done_.size()},
                    {"grop_version", prov_["grop_version"]},
                    {"git_revision", prov_["git_revision"]},
                    {"build_type", prov_["build_type"]},
                    {"machine", prov_["machine"]}};
    Json p = prov_;
    p["status"] = status;
    p["end_time"] = session["end_time"];
    p["sessions"] = Json::array({session});
    p["counts"] = {{"selected", checker_.in_shard.size()},
                   {"done", done_.size()},
                   {"ok_this_session", counts_[0]},
                   {"fallback_this_session", counts_[1]},
                   {"error_this_session", counts_[2]}};
    WriteFileAtomic(ProvenancePath(path_), p.dump(2) + "\n");
  }

  ListPtr list_;
  fs::path path_;
  RunMethod method_;
  int shard_index_ = 0, shard_count_ = 1;
  RowChecker checker_;
  std::map<std::string, int> done_;  // pair id -> its line
  size_t counts_[3] = {0, 0, 0};
  Json prov_;
  std::string start_;
  std::unique_ptr<ResultsAppender> appender_;
  std::optional<OutputLock> lock_;
};

}  // namespace

}  // namespace grop::python

// ---------------------------------------------------------------------------------------------
// Module

PYBIND11_MODULE(_grop, m) {
  using namespace grop;
  using namespace grop::python;
  m.doc() = "GROP's C++ core for Python (see the package grop and docs/python.md).";

  // The exception types live as long as the process (leaked: their handles must not be released
  // after the interpreter has gone).
  static auto& error = *new py::exception<std::runtime_error>(m, "Error", PyExc_RuntimeError);
  error.doc() =
      "Base of GROP's errors; the message is the line `grop` prints after \"grop: error: \".";
  static PyObject* const usage_error = PyErr_NewExceptionWithDoc(
      "grop.UsageError",
      "A bad value given by the user (an unknown method or option, an out-of-range value); `grop` "
      "exits 2 for these.",
      py::make_tuple(error, py::handle(PyExc_ValueError)).ptr(), nullptr);
  static PyObject* const format_error = PyErr_NewExceptionWithDoc(
      "grop.FormatError",
      "Malformed or inconsistent content of a file (a pair list that fails its hash, a rotation "
      "that is not one, a results row for a pair the list does not have); the message names the "
      "file and the field.",
      py::make_tuple(error, py::handle(PyExc_ValueError)).ptr(), nullptr);
  static PyObject* const io_error = PyErr_NewExceptionWithDoc(
      "grop.IoError", "A file that cannot be opened, read or written (a missing image).",
      py::make_tuple(error, py::handle(PyExc_OSError)).ptr(), nullptr);
  if (!usage_error || !format_error || !io_error) throw py::error_already_set();
  m.attr("UsageError") = py::handle(usage_error);
  m.attr("FormatError") = py::handle(format_error);
  m.attr("IoError") = py::handle(io_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const UsageError& e) {
      PyErr_SetString(usage_error, e.what());
    } catch (const FormatError& e) {
      PyErr_SetString(format_error, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(io_error, e.what());
    } catch (const MethodFatalError& e) {
      PyErr_SetString(error.ptr(), e.what());
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(io_error, e.what());
    } catch (const py::builtin_exception&) {
      throw;  // py::index_error, py::key_error, ...: pybind11's own translation
    } catch (const py::error_already_set&) {
      throw;
    } catch (const std::runtime_error& e) {
      // What stops a run (an image that cannot be read, a failed write), the LibTorch module
      // missing: grop.Error, with the message `grop` prints.
      PyErr_SetString(error.ptr(), e.what());
    }
  });

  m.def("version", &VersionLine,
        "The version line of the GROP build, as `grop --version` prints it.");

  // Box
  py::class_<Box>(m, "Box",
                  "An axis-aligned box in pixel-edge coordinates: top-left (x, y), size (w, h).")
      .def(py::init([](double x, double y, double w, double h) {
             return Box{x, y, w, h};
           }),
           py::arg("x"), py::arg("y"), py::arg("w"), py::arg("h"))
      .def_readonly("x", &Box::x)
      .def_readonly("y", &Box::y)
      .def_readonly("w", &Box::w)
      .def_readonly("h", &Box::h)
      .def_property_readonly(
          "xywh", [](const Box& b) { return py::make_tuple(b.x, b.y, b.w, b.h); },
          "(x, y, w, h) as a tuple")
      .def("__iter__", [](const Box& b) { return py::iter(py::make_tuple(b.x, b.y, b.w, b.h)); })
      .def("__eq__", [](const Box& a, const Box& b) { return a == b; })
      .def("__repr__", &BoxRepr);

  // PairView
  py::class_<PairView>(m, "PairView",
                       "One view of a pair as the list records it (pair_list.h): image path, "
                       "intrinsics K, object-to-camera R, the box that is cropped, inplane_deg.")
      .def_readonly("image", &PairView::image, "image path, relative to the dataset root")
      .def_property_readonly(
          "K", [](const PairView& v) { return v.K; },
          "3x3 intrinsics of the full image (pixel centres at integers)")
      .def_property_readonly(
          "R", [](const PairView& v) { return v.R; },
          "3x3 rotation, object to camera (OpenCV axes)")
      .def_readonly("bbox", &PairView::bbox, "the box that is cropped, pixel-edge coordinates")
      .def_readonly("inplane_deg", &PairView::inplane_deg)
      .def_property_readonly(
          "extra", [](const PairView& v) { return JsonToPy(v.extra); },
          "the view's other fields (mask, background, ...) as a dict")
      .def("__repr__", [](const PairView& v) {
        return "PairView(image=" + Quoted(v.image) + ", bbox=" + BoxRepr(v.bbox) +
               ", inplane_deg=" + py::repr(py::float_(v.inplane_deg)).cast<std::string>() + ")";
      });

  // Pair
  py::class_<Pair>(m, "Pair", "One pair of a list: id, object, reference and query views, R_gt.")
      .def_readonly("id", &Pair::id)
      .def_readonly("object", &Pair::object)
      .def_readonly("reference", &Pair::reference)
      .def_readonly("query", &Pair::query)
      .def_property_readonly(
          "R_gt", [](const Pair& p) { return p.R_gt; },
          "3x3 ground truth, query from reference: R_query R_reference^T")
      .def_readonly("angle_deg", &Pair::angle_deg, "the rotation angle of R_gt, degrees")
      .def_property_readonly("extra", [](const Pair& p) { return JsonToPy(p.extra); })
      .def("__repr__", [](const Pair& p) {
        return "Pair(id=" + Quoted(p.id) + ", object=" + Quoted(p.object) +
               ", angle_deg=" + py::repr(py::float_(p.angle_deg)).cast<std::string>() + ")";
      });

  // View (of a sample)
  py::class_<View>(m, "View",
                   "One view of a sample: the crop a method receives and its intrinsics, the "
                   "box, the full-image intrinsics, and when asked for the full image and the "
                   "mask. depth is None: views have none yet.")
      .def_property_readonly(
          "crop", [](const View& v) { return MatToArray(v.input.crop); },
          "the crop, H x W x 3 uint8 RGB (zero padding outside the box): byte for byte what a "
          "method's ViewInput.crop holds (a view of it, not a copy)")
      .def_property_readonly(
          "K_crop", [](const View& v) { return v.input.K_crop; }, "3x3 intrinsics of the crop")
      .def_readonly("bbox", &View::bbox, "the cropped box in the full image")
      .def_readonly("K", &View::K, "3x3 intrinsics of the full image")
      .def_property_readonly(
          "image",
          [](const View& v) -> py::object {
            if (v.input.image.empty()) return py::none();
            return MatToArray(v.input.image);
          },
          "the full image (H x W x 3 uint8 RGB, after the in-plane rotation) when the sample "
          "was loaded with full_images=True, else None")
      .def_property_readonly(
          "mask",
          [](const View& v) -> py::object {
            if (v.mask.empty()) return py::none();
            return BoolMaskToArray(v.mask);
          },
          "the object mask cropped as the image is (H x W bool) when loaded with masks=True and "
          "the view has one (a mask file or an alpha channel), else None")
      .def_property_readonly(
          "depth", [](const View&) { return py::none(); }, "None: GROP's views carry no depth yet")
      .def("__repr__", [](const View& v) {
        return "View(crop=" + std::to_string(v.input.crop.rows) + "x" +
               std::to_string(v.input.crop.cols) + ", bbox=" + BoxRepr(v.bbox) +
               (v.mask.empty() ? "" : ", mask") + (v.input.image.empty() ? "" : ", image") + ")";
      });

  // Sample
  py::class_<Sample, std::shared_ptr<Sample>>(
      m, "Sample",
      "A pair loaded for a method: the two views' crops exactly as the runner makes them "
      "(MakeViewInput), with the ground truth, which methods never receive.")
      .def_property_readonly("pair_id", [](const Sample& s) { return s.input.pair_id; })
      .def_property_readonly("object",
                             [](const Sample& s) { return s.list->list.pairs[s.index].object; })
      .def_readonly("index", &Sample::index, "the pair's index in its list")
      .def_property_readonly(
          "pair", [](const Sample& s) { return s.list->list.pairs[s.index]; }, "the Pair (a copy)")
      .def_property_readonly("R_gt",
                             [](const Sample& s) { return s.list->list.pairs[s.index].R_gt; })
      .def_property_readonly("angle_deg",
                             [](const Sample& s) { return s.list->list.pairs[s.index].angle_deg; })
      .def_property_readonly("crop_size", [](const Sample& s) { return s.options.crop_size; })
      .def_readonly("reference", &Sample::reference)
      .def_readonly("query", &Sample::query)
      .def("__repr__", [](const Sample& s) {
        return "Sample(pair_id=" + Quoted(s.input.pair_id) +
               ", object=" + Quoted(s.list->list.pairs[s.index].object) +
               ", crop_size=" + std::to_string(s.options.crop_size) + ")";
      });

  // PairList
  py::class_<List, std::shared_ptr<List>>(m, "_PairList")
      .def_static("load",
                  [](const fs::path& p) { return std::const_pointer_cast<List>(LoadList(p)); })
      .def_property_readonly("name", [](const List& l) { return l.list.name; })
      .def_property_readonly("sha256", [](const List& l) { return l.list.sha256; })
      .def_property_readonly(
          "averaging", [](const List& l) { return std::string(AveragingName(l.list.averaging)); })
      .def_property_readonly("dataset", [](const List& l) { return JsonToPy(l.list.dataset); })
      .def_property_readonly("protocol", [](const List& l) { return JsonToPy(l.list.protocol); })
      .def_property_readonly("extra", [](const List& l) { return JsonToPy(l.list.extra); })
      .def_property_readonly("source", [](const List& l) { return l.list.source; })
      .def_property_readonly("root", [](const List& l) { return l.root; })
      .def_property_readonly("objects", [](const List& l) { return l.list.Objects(); })
      .def("__len__", [](const List& l) { return l.list.pairs.size(); })
      .def("index", [](const List& l, const py::object& key) { return IndexOf(l, key); })
      .def(
          "pair",
          [](const std::shared_ptr<List>& l, const py::object& key) -> const Pair& {
            return l->list.pairs[IndexOf(*l, key)];
          },
          py::return_value_policy::reference_internal)
      .def("contains", [](const List& l, const std::string& id) { return l.list.IndexOf(id) >= 0; })
      .def(
          "sample",
          [](const std::shared_ptr<List>& l, const py::object& key, int crop_size, bool full_images,
             bool masks) {
            SampleOptions o{crop_size, full_images, masks};
            return LoadSample(l, IndexOf(*l, key), o);
          },
          py::arg("key"), py::arg("crop_size"), py::arg("full_images"), py::arg("masks"));

  // Prediction
  py::class_<ResultRow>(m, "Prediction",
                        "One results row: a method's answer for a pair (R query from reference, "
                        "score, status ok/fallback/error, message, time_s).")
      .def(py::init(&MakeRow), py::arg("pair_id"), py::arg("R") = py::none(),
           py::arg("score") = py::none(), py::arg("status") = "ok", py::arg("message") = "",
           py::arg("time_s") = py::none())
      .def_readonly("pair_id", &ResultRow::pair_id)
      .def_property_readonly(
          "R",
          [](const ResultRow& r) -> py::object {
            if (!r.R) return py::none();
            return py::cast(*r.R);
          },
          "3x3 rotation, query from reference; None on rows without one (error rows, or an R "
          "the reader refused: see R_problem)")
      .def_readonly("R_problem", &ResultRow::R_problem,
                    "why a row read from a file has no R (\"\" when it has one)")
      .def_property_readonly(
          "score", [](const ResultRow& r) { return OptDouble(r.score); },
          "the method's confidence, None when it has none")
      .def_property_readonly(
          "time_s", [](const ResultRow& r) { return OptDouble(r.time_s); },
          "seconds the method spent on the pair, None when unknown")
      .def_property_readonly("status",
                             [](const ResultRow& r) { return std::string(StatusName(r.status)); })
      .def_readonly("message", &ResultRow::message)
      .def_readonly("line", &ResultRow::line, "line in the file it was read from (0: not read)")
      .def("to_csv", &FormatResultRow, "The row as a line of a results file.")
      .def("__repr__", [](const ResultRow& r) {
        std::string s =
            "Prediction(pair_id=" + Quoted(r.pair_id) + ", status=" + Quoted(StatusName(r.status));
        if (!std::isnan(r.score))
          s += ", score=" + py::repr(py::float_(r.score)).cast<std::string>();
        if (!std::isnan(r.time_s))
          s += ", time_s=" + py::repr(py::float_(r.time_s)).cast<std::string>();
        if (!r.message.empty()) s += ", message=" + Quoted(r.message);
        return s + ")";
      });

  m.def(
      "read_results",
      [](const fs::path& path) {
        ResultsFile f = ReadResults(path);
        return f.rows;
      },
      py::arg("path"));

  // Methods
  py::class_<MethodInfo>(m, "MethodInfo", "A registered method: name, description, options.")
      .def_readonly("name", &MethodInfo::name)
      .def_readonly("description", &MethodInfo::description)
      .def_readonly("internally_parallel", &MethodInfo::internally_parallel)
      .def_readonly("wants_full_images", &MethodInfo::wants_full_images)
      .def_property_readonly(
          "options",
          [](const MethodInfo& i) {
            py::list out;
            for (const OptionSpec& s : i.options) out.append(JsonToPy(OptionSpecToJson(s)));
            return out;
          },
          "the declared options, as `grop methods --json` lists them")
      .def("__repr__", [](const MethodInfo& i) { return "MethodInfo(" + Quoted(i.name) + ")"; });
  m.def("method_names", [] { return Registry()->Names(); });
  m.def("method_info", [](const std::string& name) { return Registry()->Info(name); });

  py::class_<PyMethod, std::shared_ptr<PyMethod>>(m, "_Method")
      .def(py::init([](const std::string& name, const std::vector<std::string>& sets,
                       const py::object& options_file, const py::dict& kwargs) {
        auto pm = std::make_shared<PyMethod>();
        pm->registry = Registry();
        pm->name = name;
        pm->options = MakeMethodOptions(*pm->registry, name, sets, options_file, kwargs);
        pm->info = pm->registry->Info(name);
        pm->crop_size = CropSizeFor(pm->info, pm->options);
        return pm;
      }))
      .def_readonly("name", &PyMethod::name)
      .def_readonly("info", &PyMethod::info)
      .def_readonly("crop_size", &PyMethod::crop_size)
      .def_property_readonly("options",
                             [](const PyMethod& pm) { return JsonToPy(pm.options.Values()); })
      .def_property_readonly("source",
                             [](const PyMethod& pm) { return pm.registry->Get(pm.name).source; })
      .def("predict", &Predict, py::arg("sample"), py::arg("time_limit_s") = 0.0)
      .def("run_list",
           [](const PyMethod& pm, const std::shared_ptr<List>& l, const fs::path& out, int threads,
              int64_t limit, bool resume, int shard_index, int shard_count, double time_limit_s) {
             RunOptions o;
             o.out = out;
             o.threads = threads;
             o.limit = limit;
             o.resume = resume;
             o.shard_index = shard_index;
             o.shard_count = shard_count;
             o.time_limit_s = time_limit_s;
             const RunMethod rm = RunMethodFromRegistry(*pm.registry, pm.name, pm.options);
             RunSummary s;
             {
               py::gil_scoped_release release;
               ClearStopRequest();
               s = RunPairs(l->list, rm, o);
             }
             py::dict d;
             d["selected"] = s.selected;
             d["already_done"] = s.already_done;
             d["ran"] = s.ran;
             d["ok"] = s.ok;
             d["fallback"] = s.fallback;
             d["error"] = s.error;
             d["interrupted"] = s.interrupted;
             d["wall_s"] = s.wall_s;
             return d;
           });

  // Results writer
  py::class_<ResultsWriter>(m, "_ResultsWriter")
      .def(py::init([](const std::shared_ptr<List>& l, const fs::path& path,
                       const std::string& method, const py::object& options, int shard_index,
                       int shard_count, const std::string& source) {
             return std::make_unique<ResultsWriter>(l, path, method, options, shard_index,
                                                    shard_count, source);
           }),
           py::arg("pairs"), py::arg("path"), py::arg("method"), py::arg("options"),
           py::arg("shard_index"), py::arg("shard_count"), py::arg("source"))
      .def("write", &ResultsWriter::Write)
      .def("close", &ResultsWriter::Close)
      .def("abort", &ResultsWriter::Abort)
      .def_property_readonly("rows", &ResultsWriter::Rows)
      .def_property_readonly("path", &ResultsWriter::Path)
      .def_property_readonly("closed", &ResultsWriter::Closed)
      .def("__repr__", &ResultsWriter::Repr);
  // Checks rows against a list before anything is written (write_results).
  m.def(
      "check_rows",
      [](const std::shared_ptr<List>& l, const fs::path& path, const std::vector<ResultRow>& rows,
         int shard_index,
         int shard_count) { RowChecker(l, path, shard_index, shard_count).CheckAll(rows); },
      py::arg("pairs"), py::arg("path"), py::arg("rows"), py::arg("shard_index"),
      py::arg("shard_count"));

  // Evaluation
  py::class_<Metrics>(m, "Metrics",
                      "Figures of a set of pairs, as `grop eval` computes them: n, failures, "
                      "fallbacks, mean and median angular error (degrees), Acc@15 and Acc@30 "
                      "(percent, strictly below), mean time per pair.")
      .def_readonly("n", &Metrics::n)
      .def_readonly("failures", &Metrics::failures)
      .def_readonly("fallbacks", &Metrics::fallbacks)
      .def_readonly("mean_err_deg", &Metrics::mean_err_deg)
      .def_readonly("median_err_deg", &Metrics::median_err_deg)
      .def_readonly("acc15_pct", &Metrics::acc15_pct)
      .def_readonly("acc30_pct", &Metrics::acc30_pct)
      .def_readonly("mean_time_s", &Metrics::mean_time_s)
      .def("__repr__", [](const Metrics& x) {
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "Metrics(n=%d, failures=%d, fallbacks=%d, mean_err_deg=%.2f, "
                      "median_err_deg=%.2f, acc15_pct=%.2f, acc30_pct=%.2f)",
                      x.n, x.failures, x.fallbacks, x.mean_err_deg, x.median_err_deg, x.acc15_pct,
                      x.acc30_pct);
        return std::string(buf);
      });
  py::class_<PairOutcome>(m, "PairOutcome", "One pair's score: its error and whether it failed.")
      .def_readonly("pair_id", &PairOutcome::pair_id)
      .def_readonly("object", &PairOutcome::object)
      .def_readonly("err_deg", &PairOutcome::err_deg)
      .def_readonly("gt_angle_deg", &PairOutcome::gt_angle_deg)
      .def_readonly("failure", &PairOutcome::failure)
      .def_readonly("fallback", &PairOutcome::fallback)
      .def_readonly("problem", &PairOutcome::problem)
      .def_property_readonly("time_s", [](const PairOutcome& o) { return OptDouble(o.time_s); })
      .def("__repr__", [](const PairOutcome& o) {
        return "PairOutcome(pair_id=" + Quoted(o.pair_id) +
               ", err_deg=" + py::repr(py::float_(o.err_deg)).cast<std::string>() +
               (o.failure ? ", failure=" + Quoted(o.problem) : std::string()) +
               (o.fallback ? ", fallback" : "") + ")";
      });
  py::class_<EvalReport>(m, "EvalReport",
                         "The score of a results file or of predictions against a pair list: "
                         "`grop eval`'s figures. str() is its table, to_dict() its --json.")
      .def_readonly("pairs_name", &EvalReport::pairs_name)
      .def_readonly("pairs_sha256", &EvalReport::pairs_sha256)
      .def_property_readonly(
          "averaging", [](const EvalReport& r) { return std::string(AveragingName(r.averaging)); })
      .def_readonly("overall", &EvalReport::overall,
                    "the benchmark's figures (averaged as the list says)")
      .def_readonly("per_object", &EvalReport::per_object)
      .def_readonly("outcomes", &EvalReport::outcomes, "one per pair, in list order")
      .def_readonly("missing", &EvalReport::missing)
      .def_readonly("warnings", &EvalReport::warnings)
      .def(
          "to_dict", [](const EvalReport& r) { return JsonToPy(EvalReportToJson(r)); },
          "What `grop eval --json` prints, as a dict.")
      .def("__str__", &FormatEvalReport)
      .def("__repr__", [](const EvalReport& r) {
        char buf[256];
        std::snprintf(buf, sizeof buf, "n=%d, failures=%d, acc15_pct=%.2f, acc30_pct=%.2f",
                      r.overall.n, r.overall.failures, r.overall.acc15_pct, r.overall.acc30_pct);
        return "EvalReport(" + Quoted(r.pairs_name) + ", " + buf + ")";
      });
  m.def(
      "evaluate_file",
      [](const std::shared_ptr<List>& l, const std::string& results, bool present_only) {
        py::gil_scoped_release release;
        return EvaluateResultsFile(l->list, results, present_only);
      },
      py::arg("pairs"), py::arg("results"), py::arg("present_only"));
  m.def(
      "evaluate_rows",
      [](const std::shared_ptr<List>& l, const std::vector<ResultRow>& rows, bool present_only,
         const std::string& name) {
        // The rows as a results file would hold them: written by the writer, read by the reader.
        std::string text = std::string(kResultsHeader) + "\n";
        for (const ResultRow& r : rows) text += FormatResultRow(r);
        const ResultsFile f = ParseResults(text, name);
        return EvaluatePresent(l->list, f, name, present_only);
      },
      py::arg("pairs"), py::arg("rows"), py::arg("present_only"), py::arg("name"));
}
