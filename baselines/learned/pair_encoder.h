// The image-pair encoder shared by the learned baselines (RelPose, regression), so that they see
// the same crops and can use the same backbone as the 3D-aware method (issue 9, PROTOCOL.md):
//
//   encoder = "cnn":  each crop through the 3D-aware method's CNN encoder (ours::CnnEncoder, the
//                     same sizes: input_size, feature_size, enc_channels), global average pooled
//                     to enc_channels numbers (RelPose pools ResNet-50 to 2048 the same way);
//                     the two vectors concatenated: [B, 2 * enc_channels].
//   encoder = "ours": the whole 3D-aware backbone (encoder, lifting, self/cross attention, 3D
//                     volume; ours::OursNet::Volumes) with both volumes flattened and
//                     concatenated: [B, 2 * c3d_out * feature_size^3]. With the energy head this
//                     is the paper's "RelPose*" ablation (same backbone, energy-based head).
#pragma once

#include <torch/torch.h>

#include <string>

#include "grop/json_fields.h"
#include "methods/ours/model.h"

namespace grop::baselines {

struct PairEncoderConfig {
  std::string encoder = "cnn";  // "cnn" or "ours"
  ours::OursConfig backbone;    // sizes of the shared backbone (ours' defaults)

  int FeatureDim() const;  // length of the pair feature vector
  void Check() const;      // throws std::invalid_argument naming the field
  Json ToJson() const;
  // Reads {"encoder", "backbone"} keys of `j` (other keys are the caller's).
  static PairEncoderConfig FromJson(const Json& j);
};

struct PairEncoderImpl : torch::nn::Module {
  explicit PairEncoderImpl(const PairEncoderConfig& c);
  // Normalised crops [B, 3, S, S] of both views (learn/tensor.h) to [B, FeatureDim()].
  torch::Tensor forward(const torch::Tensor& ref, const torch::Tensor& qry);
  std::vector<torch::Tensor> EncoderParameters();  // trained at the encoder's lower rate
  std::vector<torch::Tensor> OtherParameters();

  PairEncoderConfig config;
  ours::CnnEncoder cnn{nullptr};
  ours::OursNet backbone{nullptr};
};
TORCH_MODULE(PairEncoder);

}  // namespace grop::baselines
