#include "baselines/learned/config.h"

#include <limits>
#include <stdexcept>
#include <string>

#include "grop/learn/config_fields.h"

namespace grop::baselines {

namespace {

constexpr int64_t kIntMax = std::numeric_limits<int>::max();

// FeatureDim() without overflow: INT64_MAX when beyond it.
int64_t FeatureLength(const PairEncoderConfig& c) {
  const int64_t f = c.backbone.feature_size;
  if (c.pair_feature == "correlation") return learn::SizeProduct({c.corr_turns, f * f, f * f});
  if (c.pair_feature == "matches") return learn::SizeProduct({c.corr_turns, f * f, 3});
  if (c.encoder == "xfeat") return learn::SizeProduct({2, kXFeatAdapterChannels, f / 2, f / 2});
  if (c.encoder == "cnn") return learn::SizeProduct({2, c.backbone.enc_channels});
  const int64_t s = c.volume_pool > 0 ? f / c.volume_pool : 0;
  return learn::SizeProduct({2, c.backbone.c3d_out, s, s, s});
}

// The plain fields beside the pair encoder's in "net", and under "objective".
const learn::FieldTable<RegressConfig>& RegressNetFields() {
  static const learn::FieldTable<RegressConfig> t = {{"hidden", &RegressConfig::hidden},
                                                     {"head", &RegressConfig::head}};
  return t;
}

const learn::FieldTable<RelPoseConfig>& RelPoseNetFields() {
  using C = RelPoseConfig;
  static const learn::FieldTable<C> t = {
      {"embed_dim", &C::embed_dim}, {"freqs", &C::freqs}, {"layers", &C::layers}};
  return t;
}

const learn::FieldTable<RelPoseConfig>& RelPoseObjectiveFields() {
  using C = RelPoseConfig;
  static const learn::FieldTable<C> t = {{"train_queries", &C::train_queries},
                                         {"val_rotations", &C::val_rotations},
                                         {"seed", &C::seed},
                                         {"positive_samples", &C::positive_samples},
                                         {"positive_deg", &C::positive_deg},
                                         {"near_fraction", &C::near_fraction},
                                         {"near_deg", &C::near_deg},
                                         {"peer_fraction", &C::peer_fraction}};
  return t;
}

}  // namespace

int PairEncoderConfig::FeatureDim() const {
  // Check() bounds it to int.
  return static_cast<int>(FeatureLength(*this));
}

void PairEncoderConfig::Check() const {
  if (encoder != "cnn" && encoder != "ours" && encoder != "xfeat")
    throw std::invalid_argument("encoder must be cnn, ours or xfeat");
  backbone.Check();
  if (encoder == "xfeat" && backbone.encoder != "xfeat")
    throw std::invalid_argument("encoder xfeat needs the backbone's encoder to be xfeat");
  if (encoder == "xfeat" && backbone.feature_size % 2)
    throw std::invalid_argument("encoder xfeat needs an even feature_size");
  if (volume_pool < 1 || backbone.feature_size % volume_pool != 0)
    throw std::invalid_argument("volume_pool must be a positive divisor of feature_size (" +
                                std::to_string(backbone.feature_size) + ")");
  if (pair_feature != "concat" && pair_feature != "correlation" && pair_feature != "matches")
    throw std::invalid_argument("pair_feature must be concat, correlation or matches");
  if (pair_feature != "concat" && encoder == "ours")
    throw std::invalid_argument("pair_feature " + pair_feature +
                                " needs an image encoder's cells (encoder cnn or xfeat)");
  if (!(match_temperature > 0)) throw std::invalid_argument("match_temperature must be positive");
  if (corr_turns != 1 && corr_turns != 2 && corr_turns != 4)
    throw std::invalid_argument("corr_turns must be 1, 2 or 4");
  if (FeatureLength(*this) > kIntMax)
    throw std::invalid_argument("sizes too large: the pair feature's length must fit an int");
}

Json PairEncoderConfig::ToJson() const {
  // Every field, used or not (corr_turns and match_temperature with concat; volume_pool without
  // encoder ours), so that `grop train --set` finds each of them.
  return {{"encoder", encoder},
          {"volume_pool", volume_pool},
          {"pair_feature", pair_feature},
          {"corr_turns", corr_turns},
          {"match_temperature", match_temperature},
          {"backbone", backbone.ToJson()}};
}

PairEncoderConfig PairEncoderConfig::FromJson(const Json& j) {
  // `j` is "net" of config.json's "model": the keys are named by their path in it.
  const learn::ConfigFields in("");
  in.Object(j, "net");
  PairEncoderConfig c;
  if (j.contains("encoder")) c.encoder = in.String(j.at("encoder"), "net.encoder");
  if (j.contains("volume_pool")) c.volume_pool = in.Int(j.at("volume_pool"), "net.volume_pool");
  if (j.contains("pair_feature"))
    c.pair_feature = in.String(j.at("pair_feature"), "net.pair_feature");
  if (j.contains("corr_turns")) c.corr_turns = in.Int(j.at("corr_turns"), "net.corr_turns");
  if (j.contains("match_temperature"))
    c.match_temperature = in.Number(j.at("match_temperature"), "net.match_temperature");
  if (j.contains("backbone")) c.backbone = ours::OursConfig::FromJson(j.at("backbone"));
  // encoder xfeat is the backbone's image encoder with XFeat's weights: implied, not a second
  // setting to keep in step.
  if (c.encoder == "xfeat") c.backbone.encoder = "xfeat";
  c.Check();
  return c;
}

void RegressConfig::Check() const {
  pair.Check();
  if (hidden < 1) throw std::invalid_argument("hidden must be positive");
  if (head != "mlp" && head != "turns") throw std::invalid_argument("head must be mlp or turns");
  if (head == "turns" && pair.pair_feature == "concat")
    throw std::invalid_argument("head turns needs pair_feature correlation or matches");
}

Json RegressConfig::ToJson() const {
  Json net = pair.ToJson();
  RegressNetFields().Write(*this, net);
  return {{"method", "regress"}, {"net", net}};
}

RegressConfig RegressConfig::FromJson(const Json& j) {
  const learn::ConfigFields in("");
  RegressConfig c;
  for (auto it = in.Object(j, "").begin(); it != j.end(); ++it)
    if (it.key() != "method" && it.key() != "net") in.UnknownKey(it.key());
  if (j.contains("net")) {
    const Json& n = j.at("net");
    c.pair = PairEncoderConfig::FromJson(n);
    for (auto it = n.begin(); it != n.end(); ++it)
      if (!RegressNetFields().Read(in, it.key(), *it, "net." + it.key(), c) &&
          !PairEncoderConfig::Reads(it.key()))
        in.UnknownKey("net." + it.key());
  }
  c.Check();
  return c;
}

void RelPoseConfig::Check() const {
  pair.Check();
  if (embed_dim < 1 || freqs < 1 || layers < 0)
    throw std::invalid_argument("embed_dim and freqs must be positive, layers at least 0");
  // The encoding's frequencies 2^k are float: 2^128 is inf (its sin NaN), and long before that
  // sin(2^k x) of a rotation entry is rounding noise (float's 24-bit mantissa). RelPose uses 8.
  if (freqs > kMaxFreqs)
    throw std::invalid_argument("freqs must be at most " + std::to_string(kMaxFreqs) +
                                ": the encoding's sin(2^k x) in float is rounding noise beyond, "
                                "and inf from k = 128");
  if (train_queries < 2) throw std::invalid_argument("train_queries must be at least 2");
  if (val_rotations < 1) throw std::invalid_argument("val_rotations must be positive");
  if (positive_samples < 0 || positive_samples >= train_queries)
    throw std::invalid_argument("positive_samples must be in [0, train_queries)");
  if (!(positive_deg > 0 && positive_deg <= 180))
    throw std::invalid_argument("positive_deg must be in (0, 180]");
  Draw().CheckShares();
}

Json RelPoseConfig::ToJson() const {
  Json net = pair.ToJson();
  RelPoseNetFields().Write(*this, net);
  Json objective = Json::object();
  RelPoseObjectiveFields().Write(*this, objective);
  return {{"method", "relpose"}, {"net", net}, {"objective", objective}};
}

RelPoseConfig RelPoseConfig::FromJson(const Json& j) {
  const learn::ConfigFields in("");
  RelPoseConfig c;
  for (auto it = in.Object(j, "").begin(); it != j.end(); ++it)
    if (it.key() != "method" && it.key() != "net" && it.key() != "objective")
      in.UnknownKey(it.key());
  if (j.contains("net")) {
    const Json& n = j.at("net");
    c.pair = PairEncoderConfig::FromJson(n);
    for (auto it = n.begin(); it != n.end(); ++it)
      if (!RelPoseNetFields().Read(in, it.key(), *it, "net." + it.key(), c) &&
          !PairEncoderConfig::Reads(it.key()))
        in.UnknownKey("net." + it.key());
  }
  if (j.contains("objective")) {
    const Json& o = in.Object(j.at("objective"), "objective");
    for (auto it = o.begin(); it != o.end(); ++it)
      if (!RelPoseObjectiveFields().Read(in, it.key(), *it, "objective." + it.key(), c))
        in.UnknownKey("objective." + it.key());
  }
  c.Check();
  return c;
}

}  // namespace grop::baselines
