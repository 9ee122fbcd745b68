#include "daemon/roll_learner.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace icewatch::daemon {
namespace {

namespace fs = std::filesystem;

StoredRoll Roll(double correction, double variance, int patrols, double calibration_roll) {
  StoredRoll r;
  r.learnt.known = true;
  r.learnt.roll_correction_deg = correction;
  r.learnt.variance_deg2 = variance;
  r.learnt.patrols = patrols;
  r.calibration_roll_deg = calibration_roll;
  return r;
}

std::vector<measure::PipelineCamera> Cameras(double west_roll, double east_roll) {
  std::vector<measure::PipelineCamera> cams(2);
  cams[0].id = "cam-west";
  cams[0].calibration.mount.roll_deg = west_roll;
  cams[1].id = "cam-east";
  cams[1].calibration.mount.roll_deg = east_roll;
  return cams;
}

class RollLearnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("roll_learner_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "roll_selfcal.json").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Write(const std::string& text) const { std::ofstream(path_) << text; }
  fs::path dir_;
  std::string path_;
};

TEST(RollStateJsonTest, RoundTripsAndSkipsUnknownCameras) {
  std::map<std::string, StoredRoll> rolls = {{"cam-west", Roll(-0.046, 1e-4, 3, 0.09)},
                                             {"cam-east", Roll(0.151, 2e-4, 4, -0.27)}};
  rolls["cam-north"].learnt.known = false;  // nothing learnt: not stored
  const auto back = RollStateFromJson(RollStateToJson(rolls), "test");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_DOUBLE_EQ(back.at("cam-west").learnt.roll_correction_deg, -0.046);
  EXPECT_DOUBLE_EQ(back.at("cam-east").learnt.variance_deg2, 2e-4);
  EXPECT_EQ(back.at("cam-east").learnt.patrols, 4);
  EXPECT_DOUBLE_EQ(back.at("cam-west").calibration_roll_deg, 0.09);
  EXPECT_TRUE(back.at("cam-west").learnt.known);
}

TEST(RollStateJsonTest, ErrorsNameTheFileAndField) {
  auto message = [](const nlohmann::json& j) {
    try {
      RollStateFromJson(j, "/var/lib/icewatch/roll_selfcal.json");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };

  EXPECT_NE(message({{"format", "other"}}).find("$.format"), std::string::npos);
  nlohmann::json j = RollStateToJson({{"cam-west", Roll(0.1, 1e-4, 1, 0.0)}});
  j["cameras"]["cam-west"].erase("variance_deg2");
  const std::string m = message(j);
  EXPECT_NE(m.find("/var/lib/icewatch/roll_selfcal.json"), std::string::npos) << m;
  EXPECT_NE(m.find("$.cameras.cam-west.variance_deg2"), std::string::npos) << m;
  j["cameras"]["cam-west"]["variance_deg2"] = -1.0;
  EXPECT_NE(message(j).find("variance_deg2 > 0"), std::string::npos);
}

TEST_F(RollLearnerTest, LoadsTheStoredRollAndKeepsItAcrossARestart) {
  Write(RollStateToJson({{"cam-west", Roll(-0.046, 1e-4, 3, 0.09)}}).dump());
  {
    RollLearner learner(path_);
    std::vector<measure::StationResult> stations;
    EXPECT_EQ(learner.Apply(Cameras(0.09, -0.27), 0.0, {}, &stations), 1);
    // A patrol with nothing to fit keeps the prior and saves it again.
    learner.Learn(Cameras(0.09, -0.27), 0.0, {}, {});
    EXPECT_EQ(learner.Learnt().count("cam-west"), 1u);
  }
  fs::remove(path_ + ".tmp");
  ASSERT_TRUE(fs::exists(path_));
  RollLearner restarted(path_);
  const auto learnt = restarted.Learnt();
  ASSERT_EQ(learnt.count("cam-west"), 1u);
  EXPECT_DOUBLE_EQ(learnt.at("cam-west").learnt.roll_correction_deg, -0.046);
  EXPECT_EQ(learnt.at("cam-west").learnt.patrols, 3);
}

TEST_F(RollLearnerTest, ANewCalibrationRollStartsThatCameraOver) {
  Write(RollStateToJson(
            {{"cam-west", Roll(-0.046, 1e-4, 3, 0.09)}, {"cam-east", Roll(0.15, 1e-4, 3, -0.27)}})
            .dump());
  RollLearner learner(path_);
  std::vector<measure::StationResult> stations;
  // cam-west recalibrated (roll 0.05): only cam-east's learnt roll still applies.
  EXPECT_EQ(learner.Apply(Cameras(0.05, -0.27), 0.0, {}, &stations), 1);
}

TEST_F(RollLearnerTest, AnInvalidFileIsIgnoredNotFatal) {
  Write("{ not json");
  RollLearner learner(path_);
  EXPECT_TRUE(learner.Learnt().empty());
  std::vector<measure::StationResult> stations;
  EXPECT_EQ(learner.Apply(Cameras(0.09, -0.27), 0.0, {}, &stations), 0);
}

TEST_F(RollLearnerTest, TheStoreKeepsTheRollAcrossARestartAndImportsTheOldFile) {
  // An older icewatchd's file beside the database: imported once into the store.
  Write(RollStateToJson({{"cam-west", Roll(-0.046, 1e-4, 3, 0.09)}}).dump());
  const std::string db = (dir_ / "icewatch.db").string();
  {
    Store store(db);
    RollLearner learner(&store, path_);
    EXPECT_DOUBLE_EQ(learner.Learnt().at("cam-west").learnt.roll_correction_deg, -0.046);
    ASSERT_EQ(store.LearntRolls().size(), 1u);
    EXPECT_DOUBLE_EQ(store.LearntRolls()[0].roll_correction_deg, -0.046);
  }
  fs::remove(path_);  // from now on the store alone
  Store store(db);
  RollLearner restarted(&store, path_);
  const auto learnt = restarted.Learnt();
  ASSERT_EQ(learnt.count("cam-west"), 1u);
  EXPECT_DOUBLE_EQ(learnt.at("cam-west").learnt.variance_deg2, 1e-4);
  EXPECT_EQ(learnt.at("cam-west").learnt.patrols, 3);
  EXPECT_DOUBLE_EQ(learnt.at("cam-west").calibration_roll_deg, 0.09);
  restarted.Forget();
  EXPECT_TRUE(restarted.Learnt().empty());
}

TEST(RollLearnerMemoryTest, NoPathKeepsNothingOnDisk) {
  RollLearner learner;
  std::vector<measure::StationResult> stations;
  EXPECT_EQ(learner.Apply(Cameras(0.09, -0.27), 0.0, {}, &stations), 0);
  learner.Learn(Cameras(0.09, -0.27), 0.0, {}, {});
  EXPECT_TRUE(learner.Learnt().empty());
}

}  // namespace
}  // namespace icewatch::daemon
