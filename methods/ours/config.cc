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

Json OursConfig::ToJson() const {
  return {{"encoder", encoder},
          {"freeze_encoder", freeze_encoder},
          {"input_size", input_size},
          {"feature_size", feature_size},
          {"enc_channels", enc_channels},
          {"dim", dim},
          {"heads", heads},
          {"blocks", blocks},
          {"ffn_mult", ffn_mult},
          {"c3d", c3d},
          {"c3d_out", c3d_out},
          {"agg_dim", agg_dim},
          {"attention", attention},
          {"aggregation", aggregation},
          {"mask", mask},
          {"mask_ratio", mask_ratio},
          {"mask_prob", mask_prob},
          {"turns", turns}};
}

OursConfig OursConfig::FromJson(const Json& j) {
  const learn::ConfigFields in("ours config: ");
  OursConfig c;
  for (auto it = in.Object(j, "").begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const Json& v = it.value();
    if (k == "encoder")
      c.encoder = in.String(v, k);
    else if (k == "freeze_encoder")
      c.freeze_encoder = in.Bool(v, k);
    else if (k == "input_size")
      c.input_size = in.Int(v, k);
    else if (k == "feature_size")
      c.feature_size = in.Int(v, k);
    else if (k == "enc_channels")
      c.enc_channels = in.Int(v, k);
    else if (k == "dim")
      c.dim = in.Int(v, k);
    else if (k == "heads")
      c.heads = in.Int(v, k);
    else if (k == "blocks")
      c.blocks = in.Int(v, k);
    else if (k == "ffn_mult")
      c.ffn_mult = in.Int(v, k);
    else if (k == "c3d")
      c.c3d = in.Int(v, k);
    else if (k == "c3d_out")
      c.c3d_out = in.Int(v, k);
    else if (k == "agg_dim")
      c.agg_dim = in.Int(v, k);
    else if (k == "attention")
      c.attention = in.Bool(v, k);
    else if (k == "aggregation")
      c.aggregation = in.Bool(v, k);
    else if (k == "mask")
      c.mask = in.String(v, k);
    else if (k == "mask_ratio")
      c.mask_ratio = in.Number(v, k);
    else if (k == "mask_prob")
      c.mask_prob = in.Number(v, k);
    else if (k == "turns")
      c.turns = in.Int(v, k);
    else
      in.UnknownKey(k);
  }
  c.Check();
  return c;
}

Json OursTrainConfig::ToJson() const {
  return {{"train_hypotheses", train_hypotheses},
          {"val_hypotheses", val_hypotheses},
          {"temperature", temperature},
          {"positive_deg", positive_deg},
          {"max_gt_deg", max_gt_deg},
          {"near_fraction", near_fraction},
          {"near_deg", near_deg},
          {"peer_fraction", peer_fraction},
          {"positive_samples", positive_samples},
          {"mined_fraction", mined_fraction},
          {"mine_hypotheses", mine_hypotheses},
          {"positive_loss", positive_loss},
          {"seed", seed}};
}

OursTrainConfig OursTrainConfig::FromJson(const Json& j) {
  // The keys are named by their path in config.json's "model" (the messages have no prefix).
  const learn::ConfigFields in("");
  OursTrainConfig o;
  for (auto it = in.Object(j, "objective").begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const std::string key = "objective." + k;
    if (k == "train_hypotheses")
      o.train_hypotheses = in.Int(*it, key);
    else if (k == "val_hypotheses")
      o.val_hypotheses = in.Int(*it, key);
    else if (k == "temperature")
      o.temperature = in.Number(*it, key);
    else if (k == "positive_deg")
      o.positive_deg = in.Number(*it, key);
    else if (k == "max_gt_deg")
      o.max_gt_deg = in.Number(*it, key);
    else if (k == "near_fraction")
      o.near_fraction = in.Number(*it, key);
    else if (k == "near_deg")
      o.near_deg = in.Number(*it, key);
    else if (k == "peer_fraction")
      o.peer_fraction = in.Number(*it, key);
    else if (k == "positive_samples")
      o.positive_samples = in.Int(*it, key);
    else if (k == "mined_fraction")
      o.mined_fraction = in.Number(*it, key);
    else if (k == "mine_hypotheses")
      o.mine_hypotheses = in.Int(*it, key);
    else if (k == "positive_loss")
      o.positive_loss = in.String(*it, key);
    else if (k == "seed")
      o.seed = in.Uint64(*it, key);
    else
      in.UnknownKey(key);
  }
  if (o.train_hypotheses < 2) throw std::invalid_argument("train_hypotheses must be at least 2");
  if (o.val_hypotheses < 1) throw std::invalid_argument("val_hypotheses must be positive");
  if (!(o.near_fraction >= 0 && o.near_fraction <= 1))
    throw std::invalid_argument("near_fraction must be in [0, 1]");
  if (!(o.peer_fraction >= 0 && o.peer_fraction <= 1 && o.near_fraction + o.peer_fraction <= 1))
    throw std::invalid_argument("peer_fraction must be in [0, 1 - near_fraction]");
  if (o.positive_samples < 0 || o.positive_samples >= o.train_hypotheses)
    throw std::invalid_argument("positive_samples must be in [0, train_hypotheses)");
  if (!(o.mined_fraction >= 0 && o.mined_fraction < 1))
    throw std::invalid_argument("mined_fraction must be in [0, 1)");
  if (o.positive_loss != "any" && o.positive_loss != "each")
    throw std::invalid_argument("positive_loss must be \"any\" or \"each\"");
  if (o.mine_hypotheses < 1) throw std::invalid_argument("mine_hypotheses must be positive");
  if (!(o.near_deg > 0 && o.near_deg <= 180))
    throw std::invalid_argument("near_deg must be in (0, 180]");
  return o;
}

Json OursModelJson(const OursConfig& net, const OursTrainConfig& objective) {
  return {{"method", "ours"}, {"net", net.ToJson()}, {"objective", objective.ToJson()}};
}

}  // namespace grop::ours
