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

TEST(WeightsFile, WeightsTrainedBetweenVirtualCamerasMustRunWithTheOption) {
  testing::TempDir tmp;
  const std::string weights = (tmp / "weights.pt").string();
  WriteFileAtomic(tmp / "weights.pt", "");
  // Every run before `grop train --virtual-camera` has no data.virtual_camera: the cameras' frame.
  WriteFileAtomic(tmp / "config.json", R"({"model": {"method": "ours"}, "data": {"seed": 0}})");
  TrainedWeights w = LocateWeights("ours", weights, "");
  EXPECT_FALSE(w.virtual_camera);
  EXPECT_NO_THROW(CheckWeightsFrame("ours", w, false));
  EXPECT_NO_THROW(CheckWeightsFrame("ours", w, true));  // the correction alone, measured
  WriteFileAtomic(tmp / "config.json",
                  R"({"model": {"method": "ours"}, "data": {"virtual_camera": true}})");
  w = LocateWeights("ours", weights, "");
  EXPECT_TRUE(w.virtual_camera);
  EXPECT_NO_THROW(CheckWeightsFrame("ours", w, true));
  try {
    CheckWeightsFrame("ours", w, false);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--set virtual_camera=true"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(weights), std::string::npos) << e.what();
  }
  WriteFileAtomic(tmp / "config.json",
                  R"({"model": {"method": "ours"}, "data": {"virtual_camera": "yes"}})");
  try {
    LocateWeights("ours", weights, "");
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("data.virtual_camera"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace grop::learn
