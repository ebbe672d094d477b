#include "nets/xfeat.h"

#include "grop/error.h"

#ifndef GROP_SOURCE_DIR
#define GROP_SOURCE_DIR "."
#endif

namespace grop::nets {
namespace {

namespace F = torch::nn::functional;

struct ConvSpec {
  int in, out, kernel, stride;
  bool relu;  // followed by ReLU (every conv but the last of fusion and the heads)
};

// The 27 convolutions in the published graph's order (see the header).
const std::vector<std::vector<ConvSpec>>& Blocks() {
  static const std::vector<std::vector<ConvSpec>> blocks = {
      {{1, 4, 3, 1, true}, {4, 8, 3, 2, true}, {8, 8, 3, 1, true}, {8, 24, 3, 2, true}},  // block1
      {{1, 24, 1, 1, false}},                                                             // skip1
      {{24, 24, 3, 1, true}, {24, 24, 3, 1, true}},                                       // block2
      {{24, 64, 3, 2, true}, {64, 64, 3, 1, true}, {64, 64, 1, 1, true}},                 // block3
      {{64, 64, 3, 2, true}, {64, 64, 3, 1, true}, {64, 64, 3, 1, true}},                 // block4
      {{64, 128, 3, 2, true},
       {128, 128, 3, 1, true},
       {128, 128, 3, 1, true},
       {128, 64, 1, 1, true}},                                              // block5
      {{64, 64, 3, 1, true}, {64, 64, 3, 1, true}, {64, 64, 1, 1, false}},  // block_fusion
      {{64, 64, 1, 1, true}, {64, 64, 1, 1, true}, {64, 1, 1, 1, false}},   // heatmap_head
      {{64, 64, 1, 1, true}, {64, 64, 1, 1, true}, {64, 64, 1, 1, true}, {64, 65, 1, 1, false}},
  };
  return blocks;
}

torch::nn::Conv2d MakeConv(const ConvSpec& s) {
  return torch::nn::Conv2d(torch::nn::Conv2dOptions(s.in, s.out, s.kernel)
                               .stride(s.stride)
                               .padding(s.kernel / 2)
                               .bias(true));
}

// The 1x1 layers as learn::PointwiseConv2d, so that the descriptors do not depend on the thread
// count (grop/learn/pointwise_conv.h); same parameters, so LoadOnnx and Convs() see Conv2d.
torch::nn::Sequential MakeBlock(const std::vector<ConvSpec>& specs) {
  torch::nn::Sequential seq;
  for (const ConvSpec& s : specs) {
    if (s.kernel == 1)
      seq->push_back(learn::PointwiseConv2d(s.in, s.out));
    else
      seq->push_back(MakeConv(s));
    if (s.relu) seq->push_back(torch::nn::ReLU());
  }
  return seq;
}

// XFeat's InterpolateSparse2d grid: pixel (x, y) of an H x W image to [-1, 1] by x / (W - 1),
// sampled with align_corners=False on the H/8 map, exactly as the authors' code does.
torch::Tensor SparseGrid(const torch::Tensor& xy, int64_t h_img, int64_t w_img) {
  const torch::Tensor scale =
      torch::tensor({static_cast<float>(w_img - 1), static_cast<float>(h_img - 1)});
  return (2.0 * xy / scale - 1.0).view({1, 1, -1, 2});
}

// ATen's grid_sampler interpolation modes (this LibTorch's functional API has no bicubic).
constexpr int64_t kBilinearMode = 0, kBicubicMode = 2;

torch::Tensor Sample(const torch::Tensor& map, const torch::Tensor& xy, int64_t h_img,
                     int64_t w_img, int64_t mode) {
  // map [C, h, w] -> [N, C]; zero padding, align_corners=False as XFeat's InterpolateSparse2d.
  const torch::Tensor s = at::grid_sampler(map.unsqueeze(0), SparseGrid(xy, h_img, w_img), mode,
                                           /*padding_mode=*/0, /*align_corners=*/false);
  return s.view({map.size(0), -1}).t();
}

void CheckValid(const torch::Tensor& valid, int64_t h, int64_t w) {
  if (valid.defined() && (valid.dim() != 2 || valid.size(0) != h || valid.size(1) != w ||
                          valid.scalar_type() != torch::kBool))
    throw std::invalid_argument("XFeat: the valid mask must be a [H, W] bool tensor");
}

}  // namespace

std::string XFeatDefaultPath() {
  return std::string(GROP_SOURCE_DIR "/nets/weights/xfeat.onnx");
}

XFeatImpl::XFeatImpl() {
  const auto& b = Blocks();
  block1 = register_module("block1", MakeBlock(b[0]));
  skip1 = register_module("skip1", learn::PointwiseConv2d(b[1][0].in, b[1][0].out));
  block2 = register_module("block2", MakeBlock(b[2]));
  block3 = register_module("block3", MakeBlock(b[3]));
  block4 = register_module("block4", MakeBlock(b[4]));
  block5 = register_module("block5", MakeBlock(b[5]));
  block_fusion = register_module("block_fusion", MakeBlock(b[6]));
  heatmap_head = register_module("heatmap_head", MakeBlock(b[7]));
  keypoint_head = register_module("keypoint_head", MakeBlock(b[8]));
}

std::vector<torch::nn::Conv2d> XFeatImpl::Convs() const {
  std::vector<torch::nn::Conv2d> convs;
  auto add = [&](const torch::nn::Sequential& s) {
    for (const auto& m : s->children())
      if (auto c = std::dynamic_pointer_cast<torch::nn::Conv2dImpl>(m))
        convs.push_back(torch::nn::Conv2d(c));
  };
  add(block1);
  convs.push_back(torch::nn::Conv2d(std::static_pointer_cast<torch::nn::Conv2dImpl>(skip1.ptr())));
  for (const auto* s :
       {&block2, &block3, &block4, &block5, &block_fusion, &heatmap_head, &keypoint_head})
    add(*s);
  return convs;
}

void XFeatImpl::LoadOnnx(const OnnxWeights& onnx) {
  const std::vector<const OnnxNode*> nodes = onnx.NodesOfType("Conv");
  const std::vector<torch::nn::Conv2d> convs = Convs();
  if (nodes.size() != convs.size())
    onnx.Fail("graph", "has " + std::to_string(nodes.size()) + " Conv nodes, XFeat has " +
                           std::to_string(convs.size()) + " (another network?)");
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < convs.size(); ++i) {
    const OnnxNode& n = *nodes[i];
    const auto& opt = convs[i]->options;
    const std::string where = "Conv node " + std::to_string(i) + " (" + n.outputs.at(0) + ")";
    if (n.inputs.size() != 3) onnx.Fail(where, "has no bias input");
    const int64_t k = (*opt.kernel_size())[0], s = (*opt.stride())[0];
    const int64_t p = k / 2;  // MakeConv's padding
    auto attr = [&](const char* name) {
      const auto it = n.int_attributes.find(name);
      return it == n.int_attributes.end() ? std::vector<int64_t>{} : it->second;
    };
    if (attr("kernel_shape") != std::vector<int64_t>{k, k} ||
        attr("strides") != std::vector<int64_t>{s, s} ||
        attr("pads") != std::vector<int64_t>{p, p, p, p})
      onnx.Fail(where, "kernel, stride or padding differ from XFeat's layer " + std::to_string(i));
    convs[i]->weight.copy_(onnx.Get(n.inputs[1], convs[i]->weight.sizes().vec()));
    convs[i]->bias.copy_(onnx.Get(n.inputs[2], convs[i]->bias.sizes().vec()));
  }
}

torch::Tensor XFeatImpl::Grey(const torch::Tensor& rgb) const {
  if (rgb.dim() != 4 || rgb.size(1) != 3 || rgb.size(2) % 32 || rgb.size(3) % 32)
    throw std::invalid_argument(
        "XFeat: input must be [B, 3, H, W] with H, W multiples of 32, got " +
        ShapeString(rgb.sizes().vec()));
  const torch::Tensor g = rgb.mean(1, /*keepdim=*/true);
  return F::instance_norm(g, F::InstanceNormFuncOptions().eps(1e-5));
}

torch::Tensor XFeatImpl::Fused(const torch::Tensor& grey) {
  const torch::Tensor x1 = block1->forward(grey);
  const torch::Tensor x2 =
      block2->forward(x1 + skip1->forward(F::avg_pool2d(grey, F::AvgPool2dFuncOptions(4))));
  const torch::Tensor x3 = block3->forward(x2);
  const torch::Tensor x4 = block4->forward(x3);
  const torch::Tensor x5 = block5->forward(x4);
  const std::vector<int64_t> size = {x3.size(2), x3.size(3)};
  const auto up =
      F::InterpolateFuncOptions().size(size).mode(torch::kBilinear).align_corners(false);
  return block_fusion->forward(x3 + F::interpolate(x4, up) + F::interpolate(x5, up));
}

XFeatOutput XFeatImpl::forward(const torch::Tensor& rgb) {
  const torch::Tensor grey = Grey(rgb);
  XFeatOutput out;
  out.descriptors = Fused(grey);
  out.reliability = heatmap_head->forward(out.descriptors).sigmoid();
  out.keypoint_logits = keypoint_head->forward(F::pixel_unshuffle(grey, 8));
  return out;
}

torch::Tensor XFeatImpl::Descriptors(const torch::Tensor& rgb) {
  return Fused(Grey(rgb));
}

XFeat LoadXFeat(const std::filesystem::path& file) {
  XFeat net;
  net->LoadOnnx(OnnxWeights::Read(file));
  net->eval();
  for (auto& p : net->parameters()) p.set_requires_grad(false);
  return net;
}

torch::Tensor KeypointHeatmap(const torch::Tensor& logits) {
  const torch::Tensor p = logits.softmax(1).slice(1, 0, 64);  // [B, 64, h, w]
  return F::pixel_shuffle(p, 8);                              // [B, 1, 8h, 8w]
}

void XFeatKeypointOptions::Check() const {
  if (top_k < 1) throw UsageError("top_k must be at least 1");
  if (!(threshold >= 0 && threshold < 1)) throw UsageError("threshold must be in [0, 1)");
  if (nms_size < 1 || nms_size % 2 == 0) throw UsageError("nms_size must be odd and positive");
  if (interpolation != "bicubic" && interpolation != "bilinear")
    throw UsageError("interpolation must be bicubic or bilinear");
}

XFeatKeypoints DetectAndCompute(const XFeatOutput& out, int64_t b,
                                const XFeatKeypointOptions& options, const torch::Tensor& valid) {
  torch::NoGradGuard no_grad;
  const torch::Tensor heat = KeypointHeatmap(out.keypoint_logits.select(0, b).unsqueeze(0))[0][0];
  const int64_t h = heat.size(0), w = heat.size(1);
  CheckValid(valid, h, w);
  const int pad = options.nms_size / 2;
  const torch::Tensor local_max =
      F::max_pool2d(heat.view({1, 1, h, w}),
                    F::MaxPool2dFuncOptions(options.nms_size).stride(1).padding(pad))
          .view({h, w});
  torch::Tensor keep = (heat == local_max) & (heat > options.threshold);
  if (valid.defined()) keep &= valid;
  const torch::Tensor yx = keep.nonzero();  // [N, 2] (y, x), row-major order
  const torch::Tensor ys = yx.select(1, 0), xs = yx.select(1, 1);
  torch::Tensor xy = torch::stack({xs, ys}, 1).to(torch::kFloat32);
  // Scores: heatmap at the peak (nearest) times the reliability sampled bilinearly there.
  const torch::Tensor rel = Sample(out.reliability.select(0, b), xy, h, w, kBilinearMode);
  const torch::Tensor scores_all = heat.index({ys, xs}) * rel.view({-1});
  const auto sorted = scores_all.sort(/*stable=*/true, /*dim=*/0, /*descending=*/true);
  const torch::Tensor order = std::get<1>(sorted).slice(0, 0, options.top_k);
  XFeatKeypoints k;
  k.scores = scores_all.index_select(0, order);
  xy = xy.index_select(0, order);
  if (options.subpixel && xy.size(0) > 0) {
    // Quadratic fit through the peak and its 4-neighbours, per axis; the offset is clamped to
    // half a pixel (a peak of the NMS is a local maximum, so the fit's vertex lies within it).
    const torch::Tensor x = xs.index_select(0, order);
    const torch::Tensor y = ys.index_select(0, order);
    auto at = [&](const torch::Tensor& yy, const torch::Tensor& xx) {
      return heat.index({yy.clamp(0, h - 1), xx.clamp(0, w - 1)});
    };
    const torch::Tensor c = at(y, x);
    const torch::Tensor l = at(y, x - 1), r = at(y, x + 1), u = at(y - 1, x), d = at(y + 1, x);
    auto offset = [](const torch::Tensor& m, const torch::Tensor& c0, const torch::Tensor& p) {
      const torch::Tensor den = m - 2 * c0 + p;
      return torch::where(den < -1e-12, 0.5 * (m - p) / den, torch::zeros_like(den))
          .clamp(-0.5, 0.5);
    };
    xy = xy + torch::stack({offset(l, c, r), offset(u, c, d)}, 1);
  }
  k.xy = xy;
  const int64_t mode = options.interpolation == "bicubic" ? kBicubicMode : kBilinearMode;
  k.descriptors = F::normalize(Sample(out.descriptors.select(0, b), xy, h, w, mode),
                               F::NormalizeFuncOptions().dim(1));
  return k;
}

XFeatKeypoints ExtractDense(const XFeatOutput& out, int64_t b, int top_k,
                            const torch::Tensor& valid) {
  torch::NoGradGuard no_grad;
  const torch::Tensor desc = out.descriptors.select(0, b);  // [64, h, w]
  const int64_t h = desc.size(1), w = desc.size(2);
  CheckValid(valid, 8 * h, 8 * w);
  torch::Tensor rel = out.reliability.select(0, b).reshape({-1}).clone();  // [h * w]
  const torch::Tensor idx = torch::arange(h * w);
  const torch::Tensor cx = idx.remainder(w), cy = idx.div(w, "floor");
  if (valid.defined()) {
    // The cell's centre pixel (8 c + 3.5 rounds to 8 c + 4) must be valid.
    const torch::Tensor ok = valid.index({cy * 8 + 4, cx * 8 + 4});
    rel.masked_fill_(ok.logical_not(), -1.0);
  }
  const auto sorted = rel.sort(/*stable=*/true, /*dim=*/0, /*descending=*/true);
  torch::Tensor order = std::get<1>(sorted).slice(0, 0, top_k);
  order = order.index({rel.index_select(0, order) >= 0});
  XFeatKeypoints k;
  k.scores = rel.index_select(0, order);
  k.xy =
      torch::stack({cx.index_select(0, order), cy.index_select(0, order)}, 1).to(torch::kFloat32) *
          8.0 +
      3.5;
  k.descriptors = F::normalize(desc.reshape({64, -1}).t().index_select(0, order),
                               F::NormalizeFuncOptions().dim(1));
  return k;
}

}  // namespace grop::nets
