#include "methods/ours/config.h"

#include <limits>
#include <stdexcept>

#include "grop/learn/config_fields.h"

namespace grop::ours {

void OursConfig::Check() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("ours config: " + what); };
  if (feature_size < 1) bad("feature_size must be >= 1");
  if (encoder != "cnn" && encoder != "xfeat") bad("encoder must be cnn or xfeat");
  if (encoder == "xfeat") {
    if (enc_channels != 64) bad("encoder xfeat gives 64 channels: enc_channels must be 64");
    if (input_size % 32) bad("encoder xfeat needs input_size a multiple of 32");
    const int cells = input_size / 8;
    if (cells % feature_size || ((cells / feature_size) & (cells / feature_size - 1)))
      bad("encoder xfeat: input_size / 8 must be a power-of-2 multiple of feature_size");
  }
  if (input_size % feature_size) bad("input_size must be a multiple of feature_size");
  const int stride = input_size / feature_size;
  if (stride < 1 || (stride & (stride - 1))) bad("input_size / feature_size must be a power of 2");
  // In int64: the product of two ints cannot overflow it.
  if (dim != int64_t{c3d} * feature_size) bad("dim must equal c3d * feature_size (C = C3d x D)");
  if (heads < 1 || dim % heads) bad("dim must be divisible by heads");
  if (c3d < 1 || enc_channels < 1 || c3d_out < 1 || agg_dim < 1 || blocks < 0 || ffn_mult < 1)
    bad("sizes must be positive");
  // The sizes OursNet derives in int: the aggregation's input planes and the GEGLU's width.
  constexpr int64_t kInt = std::numeric_limits<int>::max();
  if (learn::SizeProduct({3, c3d_out, feature_size}) > kInt ||
      learn::SizeProduct({2, ffn_mult, dim}) > kInt)
    bad("sizes too large: 3 * c3d_out * feature_size and 2 * ffn_mult * dim must fit an int");
  if (mask != "3d" && mask != "2d" && mask != "none") bad("mask must be 3d, 2d or none");
  if (turns < 1 || turns > 36) bad("turns must be in [1, 36]");
  if (mask_ratio < 0 || mask_ratio >= 1 || mask_prob < 0 || mask_prob > 1)
    bad("mask_ratio in [0, 1) and mask_prob in [0, 1]");
}

namespace {

const learn::FieldTable<OursConfig>& OursNetFields() {
  static const learn::FieldTable<OursConfig> t = {{"encoder", &OursConfig::encoder},
                                                  {"freeze_encoder", &OursConfig::freeze_encoder},
                                                  {"input_size", &OursConfig::input_size},
                                                  {"feature_size", &OursConfig::feature_size},
                                                  {"enc_channels", &OursConfig::enc_channels},
                                                  {"dim", &OursConfig::dim},
                                                  {"heads", &OursConfig::heads},
                                                  {"blocks", &OursConfig::blocks},
                                                  {"ffn_mult", &OursConfig::ffn_mult},
                                                  {"c3d", &OursConfig::c3d},
                                                  {"c3d_out", &OursConfig::c3d_out},
                                                  {"agg_dim", &OursConfig::agg_dim},
                                                  {"attention", &OursConfig::attention},
                                                  {"aggregation", &OursConfig::aggregation},
                                                  {"mask", &OursConfig::mask},
                                                  {"mask_ratio", &OursConfig::mask_ratio},
                                                  {"mask_prob", &OursConfig::mask_prob},
                                                  {"turns", &OursConfig::turns}};
  return t;
}

const learn::FieldTable<OursTrainConfig>& OursObjectiveFields() {
  using T = OursTrainConfig;
  static const learn::FieldTable<T> t = {{"train_hypotheses", &T::train_hypotheses},
                                         {"val_hypotheses", &T::val_hypotheses},
                                         {"temperature", &T::temperature},
                                         {"positive_deg", &T::positive_deg},
                                         {"max_gt_deg", &T::max_gt_deg},
                                         {"near_fraction", &T::near_fraction},
                                         {"near_deg", &T::near_deg},
                                         {"peer_fraction", &T::peer_fraction},
                                         {"positive_samples", &T::positive_samples},
                                         {"mined_fraction", &T::mined_fraction},
                                         {"mine_hypotheses", &T::mine_hypotheses},
                                         {"positive_loss", &T::positive_loss},
                                         {"train_scoring", &T::train_scoring},
                                         {"seed", &T::seed}};
  return t;
}

}  // namespace

Json OursConfig::ToJson() const {
  Json j = Json::object();
  OursNetFields().Write(*this, j);
  return j;
}

OursConfig OursConfig::FromJson(const Json& j) {
  const learn::ConfigFields in("ours config: ");
  OursConfig c;
  for (auto it = in.Object(j, "").begin(); it != j.end(); ++it)
    if (!OursNetFields().Read(in, it.key(), it.value(), it.key(), c)) in.UnknownKey(it.key());
  c.Check();
  return c;
}

Json OursTrainConfig::ToJson() const {
  Json j = Json::object();
  OursObjectiveFields().Write(*this, j);
  return j;
}

OursTrainConfig OursTrainConfig::FromJson(const Json& j) {
  // The keys are named by their path in config.json's "model" (the messages have no prefix).
  const learn::ConfigFields in("");
  OursTrainConfig o;
  for (auto it = in.Object(j, "objective").begin(); it != j.end(); ++it) {
    const std::string key = "objective." + it.key();
    if (!OursObjectiveFields().Read(in, it.key(), it.value(), key, o)) in.UnknownKey(key);
  }
  if (o.train_hypotheses < 2) throw std::invalid_argument("train_hypotheses must be at least 2");
  if (o.val_hypotheses < 1) throw std::invalid_argument("val_hypotheses must be positive");
  o.Draw().CheckShares();
  if (o.positive_samples < 0 || o.positive_samples >= o.train_hypotheses)
    throw std::invalid_argument("positive_samples must be in [0, train_hypotheses)");
  if (!(o.mined_fraction >= 0 && o.mined_fraction < 1))
    throw std::invalid_argument("mined_fraction must be in [0, 1)");
  if (o.positive_loss != "any" && o.positive_loss != "each")
    throw std::invalid_argument("positive_loss must be \"any\" or \"each\"");
  if (o.train_scoring != "grid" && o.train_scoring != "fast")
    throw std::invalid_argument("train_scoring must be \"grid\" or \"fast\"");
  if (o.mine_hypotheses < 1) throw std::invalid_argument("mine_hypotheses must be positive");
  return o;
}

Json OursModelJson(const OursConfig& net, const OursTrainConfig& objective) {
  return {{"method", "ours"}, {"net", net.ToJson()}, {"objective", objective.ToJson()}};
}

}  // namespace grop::ours
