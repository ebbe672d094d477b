#include "nets/lighterglue.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

namespace grop::nets {
namespace {

namespace F = torch::nn::functional;
using torch::indexing::Slice;

// The published file's weights, found through its graph.
class Graph {
 public:
  explicit Graph(const OnnxWeights& onnx) : onnx_(onnx) {
    for (const OnnxNode& n : onnx.nodes()) by_name_.emplace(n.name, &n);
  }

  // A Linear layer: the weight is the second input of the MatMul node `scope`/MatMul, [in, out];
  // the second image's twin `scope`_1/MatMul, where the graph has one, must multiply by the same
  // tensor. The bias (when the layer has one) is the initializer `param`.bias.
  void Load(torch::nn::LinearImpl& linear, const std::string& scope, const std::string& param) {
    const int64_t in = linear.options.in_features(), out = linear.options.out_features();
    const std::string node = scope + "/MatMul";
    const std::string weight = MatMulWeight(node);
    const auto twin = by_name_.find(scope + "_1/MatMul");
    if (twin != by_name_.end() && MatMulWeight(twin->first) != weight)
      onnx_.Fail("node " + twin->first, "multiplies by '" + MatMulWeight(twin->first) +
                                            "', expected '" + weight +
                                            "' (both images share the layer)");
    torch::NoGradGuard no_grad;
    linear.weight.copy_(Use(weight, {in, out}).t());
    if (linear.options.bias()) linear.bias.copy_(Use(param + ".bias", {out}));
  }

  void Load(torch::nn::LayerNormImpl& norm, const std::string& param) {
    const int64_t n = norm.options.normalized_shape().at(0);
    torch::NoGradGuard no_grad;
    norm.weight.copy_(Use(param + ".weight", {n}));
    norm.bias.copy_(Use(param + ".bias", {n}));
  }

  // Every learned tensor of the file (the named ones and the MatMul operands; not the graph's
  // shape and scalar constants) must have found its layer.
  void CheckAllUsed() const {
    for (const std::string& name : onnx_.initializer_names())
      if ((name.rfind("net.", 0) == 0 || name.rfind("onnx::MatMul", 0) == 0) && !used_.count(name))
        onnx_.Fail("initializer " + name,
                   "is not used by the port (a network with more layers or heads?)");
  }

 private:
  std::string MatMulWeight(const std::string& node) const {
    const auto it = by_name_.find(node);
    if (it == by_name_.end())
      onnx_.Fail("node " + node, "missing (is this LighterGlue with the expected layers?)");
    const OnnxNode& n = *it->second;
    if (n.op_type != "MatMul" || n.inputs.size() != 2)
      onnx_.Fail("node " + node, "is " + n.op_type + ", expected MatMul with two inputs");
    if (!onnx_.Has(n.inputs[1]))
      onnx_.Fail("node " + node, "its second input '" + n.inputs[1] + "' is not an initializer");
    return n.inputs[1];
  }

  const torch::Tensor& Use(const std::string& name, const std::vector<int64_t>& shape) {
    const torch::Tensor& t = onnx_.Get(name, shape);
    if (t.scalar_type() != torch::kFloat32) onnx_.Fail("initializer " + name, "is not float32");
    used_.insert(name);
    return t;
  }

  const OnnxWeights& onnx_;
  std::map<std::string, const OnnxNode*> by_name_;
  std::set<std::string> used_;
};

void LoadFfn(Graph& g, const torch::nn::Sequential& ffn, const std::string& scope,
             const std::string& param) {
  g.Load(*ffn->ptr<torch::nn::LinearImpl>(0), scope + "/ffn/ffn.0", param + ".ffn.0");
  g.Load(*ffn->ptr<torch::nn::LayerNormImpl>(1), param + ".ffn.1");
  g.Load(*ffn->ptr<torch::nn::LinearImpl>(3), scope + "/ffn/ffn.3", param + ".ffn.3");
}

// LightGlue's rotate_half on the last dimension: pairs (a, b) -> (-b, a).
torch::Tensor RotateHalf(const torch::Tensor& t) {
  const torch::Tensor pairs = t.unflatten(-1, {t.size(-1) / 2, 2});
  return torch::stack({-pairs.select(-1, 1), pairs.select(-1, 0)}, -1).flatten(-2);
}

// A scale factor as the graph stores it: rounded to float32 (96^-0.25 = 0.31947154, 96^0.25 =
// 3.1301692), so that the float64 port reproduces the float64 oracle to rounding.
double GraphConstant(double v) {
  return static_cast<float>(v);
}

// The exact (erf) GELU as the graph spells it: Div by sqrt(2) (the float32 1.4142135), Erf, Add 1,
// Mul x, Mul 0.5. torch's gelu uses 1/sqrt(2) in double; the network amplifies that 2e-8 to 6e-7
// in its scores.
torch::Tensor GraphGelu(const torch::Tensor& x) {
  return x * ((x / GraphConstant(std::sqrt(2.0))).erf() + 1) * 0.5;
}

// [B, N, H * d] -> [B, H, N, d]
torch::Tensor SplitHeads(const torch::Tensor& t, int64_t heads) {
  return t.unflatten(-1, {heads, t.size(-1) / heads}).transpose(1, 2);
}
// [B, H, N, d] -> [B, N, H * d]
torch::Tensor MergeHeads(const torch::Tensor& t) {
  return t.transpose(1, 2).flatten(2);
}

void CheckPair(const torch::Tensor& kpts, const torch::Tensor& desc, int64_t dim,
               torch::ScalarType type, const char* which) {
  if (kpts.dim() != 2 || kpts.size(1) != 2 || desc.dim() != 2 || desc.size(1) != dim ||
      desc.size(0) != kpts.size(0) || kpts.scalar_type() != type || desc.scalar_type() != type)
    throw std::invalid_argument(
        std::string("LighterGlue: image ") + which + " needs " + c10::toString(type) +
        " kpts [N, 2] and desc [N, " + std::to_string(dim) + "] (the weights' type), got " +
        ShapeString(kpts.sizes().vec()) + " and " + ShapeString(desc.sizes().vec()));
}

}  // namespace

std::string LighterGlueDefaultPath() {
  return std::string(GROP_SOURCE_DIR "/nets/weights/lighterglue_L3.onnx");
}

void LighterGlueOptions::Check() const {
  if (input_dim < 1 || descriptor_dim < 2 || num_heads < 1 || num_layers < 1 ||
      descriptor_dim % num_heads || (descriptor_dim / num_heads) % 2)
    throw std::invalid_argument(
        "LighterGlue: need dims >= 1, at least one layer, and an even head size");
}

torch::nn::Sequential LighterGlueFfn(int64_t dim) {
  return torch::nn::Sequential(
      torch::nn::Linear(2 * dim, 2 * dim),
      torch::nn::LayerNorm(torch::nn::LayerNormOptions({2 * dim}).eps(GraphConstant(1e-5))),
      torch::nn::Functional(GraphGelu), torch::nn::Linear(2 * dim, dim));
}

LighterGlueSelfBlockImpl::LighterGlueSelfBlockImpl(int64_t dim, int64_t heads_)
    : heads(heads_), head_dim(dim / heads_) {
  Wqkv = register_module("Wqkv", torch::nn::Linear(dim, 3 * dim));
  out_proj = register_module("out_proj", torch::nn::Linear(dim, dim));
  ffn = register_module("ffn", LighterGlueFfn(dim));
}

torch::Tensor LighterGlueSelfBlockImpl::forward(const torch::Tensor& x, const torch::Tensor& cos,
                                                const torch::Tensor& sin) {
  // [B, N, 3D] -> [B, N, H, d, 3] -> [B, H, N, d, 3]: channel (h d + i) 3 + j is part j of i.
  const torch::Tensor qkv = Wqkv->forward(x).unflatten(-1, {heads, head_dim, 3}).transpose(1, 2);
  const torch::Tensor q = qkv.select(-1, 0), k = qkv.select(-1, 1), v = qkv.select(-1, 2);
  const double s = GraphConstant(std::pow(static_cast<double>(head_dim), -0.25));
  const torch::Tensor qr = (q * cos + RotateHalf(q) * sin) * s;
  const torch::Tensor kr = (k * cos + RotateHalf(k) * sin) * s;
  const torch::Tensor context = qr.matmul(kr.transpose(-1, -2)).softmax(-1).matmul(v);
  const torch::Tensor message = out_proj->forward(MergeHeads(context));
  return x + ffn->forward(torch::cat({x, message}, -1));
}

LighterGlueCrossBlockImpl::LighterGlueCrossBlockImpl(int64_t dim, int64_t heads_)
    : heads(heads_), head_dim(dim / heads_) {
  to_qk = register_module("to_qk", torch::nn::Linear(dim, dim));
  to_v = register_module("to_v", torch::nn::Linear(dim, dim));
  to_out = register_module("to_out", torch::nn::Linear(dim, dim));
  ffn = register_module("ffn", LighterGlueFfn(dim));
}

std::pair<torch::Tensor, torch::Tensor> LighterGlueCrossBlockImpl::forward(
    const torch::Tensor& x0, const torch::Tensor& x1) {
  const double s = GraphConstant(std::pow(static_cast<double>(head_dim), -0.25));
  const torch::Tensor qk0 = SplitHeads(to_qk->forward(x0), heads) * s;
  const torch::Tensor qk1 = SplitHeads(to_qk->forward(x1), heads) * s;
  const torch::Tensor v0 = SplitHeads(to_v->forward(x0), heads);
  const torch::Tensor v1 = SplitHeads(to_v->forward(x1), heads);
  const torch::Tensor sim = qk0.matmul(qk1.transpose(-1, -2));  // [B, H, N0, N1]
  const torch::Tensor m0 = to_out->forward(MergeHeads(sim.softmax(-1).matmul(v1)));
  const torch::Tensor m1 =
      to_out->forward(MergeHeads(sim.transpose(-1, -2).softmax(-1).matmul(v0)));
  return {x0 + ffn->forward(torch::cat({x0, m0}, -1)), x1 + ffn->forward(torch::cat({x1, m1}, -1))};
}

LighterGlueLayerImpl::LighterGlueLayerImpl(int64_t dim, int64_t heads) {
  self_attn = register_module("self_attn", LighterGlueSelfBlock(dim, heads));
  cross_attn = register_module("cross_attn", LighterGlueCrossBlock(dim, heads));
}

LighterGlueImpl::LighterGlueImpl(const LighterGlueOptions& options_) : options(options_) {
  options.Check();
  const int64_t d = options.descriptor_dim, h = options.num_heads;
  input_proj = register_module("input_proj", torch::nn::Linear(options.input_dim, d));
  posenc_Wr = register_module(
      "posenc_Wr", torch::nn::Linear(torch::nn::LinearOptions(2, d / h / 2).bias(false)));
  torch::nn::ModuleList transformers;
  for (int64_t i = 0; i < options.num_layers; ++i) {
    layers.push_back(LighterGlueLayer(d, h));
    transformers->push_back(layers.back());
  }
  register_module("transformers", transformers);
  final_proj = register_module("final_proj", torch::nn::Linear(d, d));
  matchability = register_module("matchability", torch::nn::Linear(d, 1));
}

void LighterGlueImpl::LoadOnnx(const OnnxWeights& onnx) {
  Graph g(onnx);
  g.Load(*input_proj, "/net/input_proj", "net.input_proj");
  g.Load(*posenc_Wr, "/net/posenc/Wr", "net.posenc.Wr");
  for (size_t i = 0; i < layers.size(); ++i) {
    const std::string scope = "/net/transformers." + std::to_string(i),
                      param = "net.transformers." + std::to_string(i);
    LighterGlueSelfBlock& sa = layers[i]->self_attn;
    g.Load(*sa->Wqkv, scope + "/self_attn/Wqkv", param + ".self_attn.Wqkv");
    g.Load(*sa->out_proj, scope + "/self_attn/out_proj", param + ".self_attn.out_proj");
    LoadFfn(g, sa->ffn, scope + "/self_attn", param + ".self_attn");
    LighterGlueCrossBlock& ca = layers[i]->cross_attn;
    g.Load(*ca->to_qk, scope + "/cross_attn/to_qk", param + ".cross_attn.to_qk");
    g.Load(*ca->to_v, scope + "/cross_attn/to_v", param + ".cross_attn.to_v");
    g.Load(*ca->to_out, scope + "/cross_attn/to_out", param + ".cross_attn.to_out");
    LoadFfn(g, ca->ffn, scope + "/cross_attn", param + ".cross_attn");
  }
  // The assignment head of the last layer (the original has one per layer for early stopping;
  // the published file keeps only the last).
  const std::string last = std::to_string(layers.size() - 1);
  g.Load(*final_proj, "/net/log_assignment." + last + "/final_proj",
         "net.log_assignment." + last + ".final_proj");
  g.Load(*matchability, "/net/log_assignment." + last + "/matchability",
         "net.log_assignment." + last + ".matchability");
  g.CheckAllUsed();
}

torch::Tensor LighterGlueImpl::forward(const torch::Tensor& kpts0, const torch::Tensor& kpts1,
                                       const torch::Tensor& desc0, const torch::Tensor& desc1) {
  // Positional encodings: [B, N, 2] -> cos, sin [B, 1, N, head_dim], frequencies interleaved.
  // The phases are computed in float64: with pixel keypoints they reach thousands of radians,
  // where float32 would lose 1e-4 rad (the graph's own float32 evaluation does).
  auto encode = [&](const torch::Tensor& kpts) {
    const torch::Tensor p = kpts.to(torch::kFloat64)
                                .matmul(posenc_Wr->weight.to(torch::kFloat64).t())
                                .repeat_interleave(2, -1)
                                .unsqueeze(1);
    return std::pair{p.cos().to(kpts.scalar_type()), p.sin().to(kpts.scalar_type())};
  };
  const auto [cos0, sin0] = encode(kpts0);
  const auto [cos1, sin1] = encode(kpts1);
  torch::Tensor x0 = input_proj->forward(desc0), x1 = input_proj->forward(desc1);
  for (LighterGlueLayer& layer : layers) {
    x0 = layer->self_attn->forward(x0, cos0, sin0);
    x1 = layer->self_attn->forward(x1, cos1, sin1);
    std::tie(x0, x1) = layer->cross_attn->forward(x0, x1);
  }
  const double scale = GraphConstant(std::pow(static_cast<double>(options.descriptor_dim), 0.25));
  const torch::Tensor md0 = final_proj->forward(x0) / scale, md1 = final_proj->forward(x1) / scale;
  const torch::Tensor sim = md0.matmul(md1.transpose(1, 2));  // [B, N0, N1]
  const torch::Tensor z0 = matchability->forward(x0), z1 = matchability->forward(x1);  // [B, N, 1]
  const int64_t b = sim.size(0), n0 = sim.size(1), n1 = sim.size(2);
  torch::Tensor scores = sim.new_zeros({b, n0 + 1, n1 + 1});
  scores.index_put_({Slice(), Slice(0, n0), Slice(0, n1)},
                    (sim.log_softmax(2) + sim.log_softmax(1)) +
                        (F::logsigmoid(z0) + F::logsigmoid(z1).transpose(1, 2)));
  scores.index_put_({Slice(), Slice(0, n0), n1}, F::logsigmoid(-z0).squeeze(-1));
  scores.index_put_({Slice(), n0, Slice(0, n1)}, F::logsigmoid(-z1).squeeze(-1));
  return scores;
}

LighterGlueMatches LighterGlueImpl::Match(const torch::Tensor& kpts0, const torch::Tensor& kpts1,
                                          const torch::Tensor& desc0, const torch::Tensor& desc1,
                                          double threshold) {
  const torch::ScalarType type = input_proj->weight.scalar_type();
  CheckPair(kpts0, desc0, options.input_dim, type, "0");
  CheckPair(kpts1, desc1, options.input_dim, type, "1");
  c10::InferenceMode inference;
  const int64_t n0 = kpts0.size(0), n1 = kpts1.size(0);
  LighterGlueMatches out;
  if (n0 == 0 || n1 == 0) {
    out.matches = torch::empty({0, 2}, torch::kInt64);
    out.scores = torch::empty({0}, type);
    return out;
  }
  const torch::Tensor scores =
      forward(kpts0.unsqueeze(0), kpts1.unsqueeze(0), desc0.unsqueeze(0), desc1.unsqueeze(0))
          .index({0, Slice(0, n0), Slice(0, n1)});
  const auto [max0, m0] = scores.max(1);                // best j for each i
  const torch::Tensor m1 = std::get<1>(scores.max(0));  // best i for each j
  const torch::Tensor mscores = max0.exp();
  torch::Tensor keep = m1.index_select(0, m0) == torch::arange(n0, m0.options());
  if (threshold > 0) keep = keep & (mscores > threshold);
  const torch::Tensor i = keep.nonzero().squeeze(1);
  out.matches = torch::stack({i, m0.index_select(0, i)}, 1);
  out.scores = mscores.index_select(0, i);
  return out;
}

LighterGlue LoadLighterGlue(const std::filesystem::path& file) {
  LighterGlue net;
  net->LoadOnnx(OnnxWeights::Read(file));
  net->eval();
  for (auto& p : net->parameters()) p.set_requires_grad(false);
  return net;
}

torch::Tensor NormalizeLighterGlueKeypoints(const torch::Tensor& kpts, int64_t width,
                                            int64_t height) {
  if (kpts.size(-1) != 2 || width < 1 || height < 1)
    throw std::invalid_argument("NormalizeLighterGlueKeypoints: need [..., 2] and a size >= 1");
  const torch::Tensor shift = torch::tensor({width / 2.0, height / 2.0}, kpts.options());
  return (kpts - shift) / (std::max(width, height) / 2.0);
}

}  // namespace grop::nets
