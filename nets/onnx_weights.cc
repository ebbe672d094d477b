#include "nets/onnx_weights.h"

#include <onnx/onnx_pb.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "grop/error.h"
#include "grop/sha256.h"

namespace grop::nets {
namespace {

std::vector<int64_t> Dims(const onnx::TensorProto& t) {
  return std::vector<int64_t>(t.dims().begin(), t.dims().end());
}

// The tensor's values as a LibTorch tensor of `shape`; copies, so the result owns its memory.
template <typename T>
torch::Tensor FromRepeatedOrRaw(const onnx::TensorProto& t, const std::vector<int64_t>& shape,
                                const google::protobuf::RepeatedField<T>& repeated,
                                torch::ScalarType type, const OnnxWeights& file) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  torch::Tensor out = torch::empty(shape, torch::TensorOptions().dtype(type));
  if (t.has_raw_data()) {
    if (static_cast<int64_t>(t.raw_data().size()) != n * static_cast<int64_t>(sizeof(T)))
      file.Fail("initializer " + t.name(), "raw_data holds " + std::to_string(t.raw_data().size()) +
                                               " bytes, shape " + ShapeString(shape) + " needs " +
                                               std::to_string(n * sizeof(T)));
    // ONNX stores raw_data little-endian, as is every machine GROP builds on (x86_64, arm64).
    std::memcpy(out.data_ptr(), t.raw_data().data(), t.raw_data().size());
  } else {
    if (repeated.size() != n)
      file.Fail("initializer " + t.name(), "holds " + std::to_string(repeated.size()) +
                                               " values, shape " + ShapeString(shape) + " needs " +
                                               std::to_string(n));
    std::memcpy(out.data_ptr(), repeated.data(), n * sizeof(T));
  }
  return out;
}

}  // namespace

std::string ShapeString(const std::vector<int64_t>& shape) {
  std::ostringstream s;
  s << "[";
  for (size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  s << "]";
  return s.str();
}

void OnnxWeights::Fail(const std::string& field, const std::string& what) const {
  throw FormatError(file_.string(), field, what);
}

OnnxWeights OnnxWeights::Read(const std::filesystem::path& file) {
  OnnxWeights w;
  w.file_ = file;
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IoError(file.string() + ": cannot open the ONNX model");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(file.string() + ": cannot read the ONNX model");
  w.sha256_ = Sha256Hex(bytes);
  onnx::ModelProto model;
  // ParseFromString fails on a truncated or foreign file (a protobuf message cannot end inside a
  // field); an empty message parses, so a model without a graph is refused below too.
  if (!model.ParseFromString(bytes) || !model.has_graph() || model.graph().node_size() == 0)
    w.Fail("", "not a complete ONNX model (truncated, or another kind of file)");
  for (const auto& op : model.opset_import())
    if (op.domain().empty() || op.domain() == "ai.onnx") w.opset_ = op.version();
  const onnx::GraphProto& g = model.graph();
  for (const onnx::TensorProto& t : g.initializer()) {
    const std::vector<int64_t> shape = Dims(t);
    torch::Tensor v;
    switch (t.data_type()) {
      case onnx::TensorProto::FLOAT:
        v = FromRepeatedOrRaw<float>(t, shape, t.float_data(), torch::kFloat32, w);
        break;
      case onnx::TensorProto::INT64:
        v = FromRepeatedOrRaw<int64_t>(t, shape, t.int64_data(), torch::kInt64, w);
        break;
      default:
        w.Fail("initializer " + t.name(),
               "unsupported data type " + std::to_string(t.data_type()) + " (FLOAT or INT64)");
    }
    if (w.tensors_.count(t.name())) w.Fail("initializer " + t.name(), "appears twice");
    w.tensors_.emplace(t.name(), std::move(v));
    w.order_.push_back(t.name());
  }
  for (const onnx::NodeProto& n : g.node()) {
    OnnxNode node;
    node.op_type = n.op_type();
    node.name = n.name();
    node.inputs.assign(n.input().begin(), n.input().end());
    node.outputs.assign(n.output().begin(), n.output().end());
    for (const onnx::AttributeProto& a : n.attribute()) {
      if (a.type() == onnx::AttributeProto::INTS)
        node.int_attributes[a.name()].assign(a.ints().begin(), a.ints().end());
      else if (a.type() == onnx::AttributeProto::INT)
        node.int_attributes[a.name()] = {a.i()};
    }
    w.nodes_.push_back(std::move(node));
  }
  return w;
}

const torch::Tensor& OnnxWeights::Get(const std::string& name,
                                      const std::vector<int64_t>& shape) const {
  const auto it = tensors_.find(name);
  if (it == tensors_.end()) Fail("initializer " + name, "missing (is this the right network?)");
  const std::vector<int64_t> got(it->second.sizes().begin(), it->second.sizes().end());
  if (got != shape)
    Fail("initializer " + name,
         "shape " + ShapeString(got) + ", expected " + ShapeString(shape) + " (another network?)");
  return it->second;
}

std::vector<const OnnxNode*> OnnxWeights::NodesOfType(const std::string& op_type) const {
  std::vector<const OnnxNode*> out;
  for (const OnnxNode& n : nodes_)
    if (n.op_type == op_type) out.push_back(&n);
  return out;
}

}  // namespace grop::nets
