// The config.json beside a learned method's weights (grop/learn/weights_file.h).
#include "grop/learn/weights_file.h"

#include <gtest/gtest.h>

#include "grop/error.h"
#include "grop/files.h"
#include "test_util.h"

namespace grop::learn {
namespace {

TEST(WeightsFile, ReadsTheModelAndRefusesAnotherMethodsWeights) {
  testing::TempDir tmp;
  const std::string weights = (tmp / "weights.pt").string();
  EXPECT_THROW(LocateWeights("relpose", weights, ""), UsageError);  // no weights
  WriteFileAtomic(tmp / "weights.pt", "");
  EXPECT_THROW(LocateWeights("relpose", "", weights), UsageError);  // no config.json
  WriteFileAtomic(tmp / "config.json", R"({"model": {"method": "relpose", "net": {}}})");
  const TrainedWeights w = LocateWeights("relpose", "", weights);
  EXPECT_EQ(w.weights, tmp / "weights.pt");
  EXPECT_EQ(w.model.at("net"), Json::object());
  try {
    LocateWeights("regress", weights, "");
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("model.method"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace grop::learn
