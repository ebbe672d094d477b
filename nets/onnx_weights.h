// Reads the weights of a published ONNX model into LibTorch tensors.
//
// GROP runs pretrained networks (XFeat, LighterGlue: nets/xfeat.h, nets/lighterglue.h) in
// LibTorch, ported layer by layer; the ONNX files are shipped as published (nets/weights/) and
// only their initializers (the weights) and the graph's node list are read here, through the
// protobuf classes of Debian's libonnx-dev (onnx/onnx_pb.h). No ONNX runtime is involved: Debian
// 12 packages none. A port matches each tensor to its layer by name or by graph order and checks
// its shape with Get(), so that a file of another network fails naming the file and the tensor.
//
// Supported initializer types: FLOAT (stored as raw_data or float_data) and INT64 (raw_data or
// int64_data), which is all the two published files use; another type is a FormatError.
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace grop::nets {

struct OnnxNode {
  std::string op_type;  // "Conv", "MatMul", ...
  std::string name;
  std::vector<std::string> inputs, outputs;
  std::map<std::string, std::vector<int64_t>> int_attributes;  // ints and int attributes
};

class OnnxWeights {
 public:
  // Parses `file`; throws IoError when it cannot be read, FormatError(file, ...) when it is not a
  // complete ONNX model (a truncated file fails here) or holds an unsupported tensor type.
  static OnnxWeights Read(const std::filesystem::path& file);

  // The initializer `name` with exactly `shape`; FormatError naming the file and the tensor when
  // it is missing or has another shape. The tensor is float32 or int64, contiguous, owned.
  const torch::Tensor& Get(const std::string& name, const std::vector<int64_t>& shape) const;
  bool Has(const std::string& name) const { return tensors_.count(name) != 0; }
  // Every initializer by name.
  const std::map<std::string, torch::Tensor>& tensors() const { return tensors_; }

  // The graph's nodes in file (topological) order, e.g. the Conv nodes of a backbone.
  const std::vector<OnnxNode>& nodes() const { return nodes_; }
  std::vector<const OnnxNode*> NodesOfType(const std::string& op_type) const;
  // Names of the initializers, in file order.
  const std::vector<std::string>& initializer_names() const { return order_; }
  const std::filesystem::path& file() const { return file_; }
  int64_t opset() const { return opset_; }
  // SHA-256 of the file's bytes (hex), for provenance.
  const std::string& sha256() const { return sha256_; }

  // A FormatError about this file and `field` (for a port's own checks of the graph).
  [[noreturn]] void Fail(const std::string& field, const std::string& what) const;

 private:
  std::filesystem::path file_;
  std::map<std::string, torch::Tensor> tensors_;
  std::vector<std::string> order_;
  std::vector<OnnxNode> nodes_;
  int64_t opset_ = 0;
  std::string sha256_;
};

// "[64, 1, 3, 3]"
std::string ShapeString(const std::vector<int64_t>& shape);

}  // namespace grop::nets
