// The daemon's reference keyframes (issue 20): encoding, the rules for using a stored one, and,
// against the simulator, that the first patrol stores one per station and camera, a restart
// (the store opened again, a new measurer) registers the next patrol's frames to the same
// keyframe, and forgetting them makes the next patrol build them again.
#include "daemon/reference_keyframes.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "daemon/station_measurer.h"
#include "measure/calibration.h"
#include "measure/ptz_pose.h"
#include "measure/sim_camera_testing.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::daemon {
namespace {

namespace fs = std::filesystem;

measure::KeyframeStore::Keyframe SampleKeyframe() {
  measure::KeyframeStore::Keyframe key;
  key.gray = cv::Mat(40, 64, CV_8U);
  cv::randu(key.gray, 0, 256);
  key.land_mask = cv::Mat::zeros(40, 64, CV_8U);
  key.land_mask(cv::Rect(0, 0, 64, 12)).setTo(255);
  key.pointing = {123.25, 2.5, -0.125};
  key.reported_pointing = measure::Pointing{123.5, 2.25, 0.0};
  key.intrinsics = {2000.0, 2001.0, 31.5, 19.5};
  key.absolute_depression_sigma_deg = 0.01;
  return key;
}

TEST(DaemonReferenceTest, EncodesAndDecodesAKeyframeExactly) {
  const auto key = SampleKeyframe();
  const ReferenceRecord r = ReferenceFromKeyframe(key, "s03", "cam-west", FromUnixMs(1000),
                                                  {10.0, 5.0, 0.3}, R"({"mount":1})");
  EXPECT_EQ(r.quality, 1.0);
  EXPECT_EQ(r.poor_patrols, 0);
  const auto back = KeyframeFromReference(r);
  EXPECT_EQ(cv::norm(back.gray, key.gray, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(back.land_mask, key.land_mask, cv::NORM_INF), 0.0);
  EXPECT_DOUBLE_EQ(back.pointing.azimuth_deg, 123.25);
  EXPECT_DOUBLE_EQ(back.pointing.roll_deg, -0.125);
  ASSERT_TRUE(back.reported_pointing.has_value());
  EXPECT_DOUBLE_EQ(back.reported_pointing->depression_deg, 2.25);
  EXPECT_DOUBLE_EQ(back.intrinsics.fy, 2001.0);
  EXPECT_DOUBLE_EQ(back.absolute_depression_sigma_deg, 0.01);
}

TEST(DaemonReferenceTest, ACorruptBlobIsAnErrorNamingStationAndCamera) {
  ReferenceRecord r = ReferenceFromKeyframe(SampleKeyframe(), "s03", "cam-west", FromUnixMs(0),
                                            {10.0, 5.0, 0.3}, "");
  r.land.assign(100, 7);
  try {
    KeyframeFromReference(r);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("s03"), std::string::npos) << m;
    EXPECT_NE(m.find("cam-west"), std::string::npos) << m;
    EXPECT_NE(m.find("land mask"), std::string::npos) << m;
  }
}

TEST(DaemonReferenceTest, AStoredKeyframeServesOnlyItsPoseAndCalibration) {
  const ReferenceRecord r = ReferenceFromKeyframe(SampleKeyframe(), "s03", "cam-west",
                                                  FromUnixMs(0), {179.8, 5.0, 0.3}, "cal-A");
  ReferencePolicy p;
  std::string why;
  EXPECT_TRUE(ReferenceMatches(r, {-179.9, 5.2, 0.3}, "cal-A", p, &why)) << why;  // wraps
  EXPECT_FALSE(ReferenceMatches(r, {179.8, 5.0, 0.3}, "cal-B", p, &why));
  EXPECT_NE(why.find("calibration"), std::string::npos) << why;
  EXPECT_FALSE(ReferenceMatches(r, {179.8, 5.8, 0.3}, "cal-A", p, &why));
  EXPECT_NE(why.find("pose moved"), std::string::npos) << why;
  EXPECT_FALSE(ReferenceMatches(r, {179.8, 5.0, 0.35}, "cal-A", p, &why));
  EXPECT_NE(why.find("zoom"), std::string::npos) << why;
  p.refresh_patrols = 0;
  EXPECT_THROW(p.Check(), std::invalid_argument);
}

// ---- against the simulator ----

const std::string kScenario = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

class DaemonReferenceSimTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("icewatch_reference_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    scenario_ = std::make_shared<sim::Scenario>(sim::LoadScenario(kScenario));
    sim::RenderOptions ro;
    ro.noise_seed = 5;
    ro.truth_mask = false;
    renderer_ = std::make_unique<sim::Renderer>(*scenario_, ro);
    // The site as a user knows it, the scenario's true installation as the calibration file.
    cfg_.site.surface_up_m = scenario_->surface_up_m;
    for (const auto& p : scenario_->reservoir) cfg_.site.shoreline_enu.push_back(p);
    for (const auto& g : scenario_->gcps) cfg_.site.gcps.push_back({g.id, g.enu});
    nlohmann::json cal = {{"cameras", nlohmann::json::object()}};
    for (const auto& c : scenario_->cameras) {
      CameraConfig cc;
      cc.id = c.id;
      cc.position_enu = c.enu;
      cc.lens.width_px = c.sensor.width;
      cc.lens.height_px = c.sensor.height;
      cc.lens.pixel_um = c.sensor.pixel_um;
      cc.lens.zoom_curve_mm = c.lens.zoom_curve_mm;
      cc.lens.k1 = c.lens.k1;
      cc.lens.k2 = c.lens.k2;
      cfg_.cameras.push_back(cc);
      cal["cameras"][c.id] = measure::CalibrationToJson(measure::testing::TrueCalibration(c));
    }
    cfg_.site.calibration_file = (dir_ / "calibration.json").string();
    std::ofstream(cfg_.site.calibration_file) << cal.dump();
    cfg_.storage.database = (dir_ / "icewatch.db").string();
    cfg_.measurement.method = "stereo";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // One station: both cameras aimed at the north shore (land above the water in the frame),
  // in ice epoch `epoch`, the heads off their reported pose by (dpan, dtilt) degrees.
  StationObservations Station(int epoch, double dpan, double dtilt) {
    StationObservations st;
    st.station = "s01";
    const auto t = scenario_->ice.at(epoch).from + std::chrono::hours(2);
    for (const auto& c : scenario_->cameras) {
      const measure::CameraCalibration cal = measure::testing::TrueCalibration(c);
      const measure::LensDatasheet lens = measure::testing::LensOf(c);
      const measure::AimResult aim = measure::AimAtGroundPoint(
          c.enu, cal.mount, lens, cal.LensAt(0.0), {10.0, 95.0, scenario_->surface_up_m}, 0.08);
      const measure::CameraView truth = measure::ViewFromCalibration(
          c.enu, lens, cal, aim.pan_deg + dpan, aim.tilt_deg + dtilt, aim.zoom);
      sim::TruePointing tp;
      tp.azimuth_deg = measure::RadToDeg(truth.angles.azimuth_rad);
      tp.depression_deg = measure::RadToDeg(truth.angles.depression_rad);
      tp.roll_deg = measure::RadToDeg(truth.angles.roll_rad);
      tp.zoom = aim.zoom;
      StationCapture cap;
      cap.camera_id = c.id;
      cap.station = st.station;
      cap.frame = drivers::Frame{renderer_->Render(c, tp, t).image, Clock::now(), 1};
      cap.reported = drivers::PtzPosition{aim.pan_deg, aim.tilt_deg, aim.zoom};
      st.captures.push_back(cap);
    }
    return st;
  }

  static const nlohmann::json& Stats(const IceMeasurement& m, const std::string& camera) {
    for (const auto& s : m.stats) {
      if (s.camera_id == camera) return s.segmentation;
    }
    throw std::runtime_error("no stats for " + camera);
  }

  fs::path dir_;
  Config cfg_;
  std::shared_ptr<sim::Scenario> scenario_;
  std::unique_ptr<sim::Renderer> renderer_;
};

TEST_F(DaemonReferenceSimTest, ARestartRegistersToTheSameKeyframeAndAResetForgetsIt) {
  std::vector<ReferenceRecord> first;
  {
    Store store(cfg_.storage.database);
    auto measurer = MakeStationMeasurer(cfg_, &store);
    const IceMeasurement m = measurer->Measure({Station(0, 0.03, -0.02)}, cfg_);
    for (const auto& c : cfg_.cameras) EXPECT_FALSE(Stats(m, c.id).at("keyframe").get<bool>());
    first = store.ReferenceList();
    ASSERT_EQ(first.size(), 2u) << "one keyframe per camera of the station";
    for (const auto& r : first) {
      EXPECT_EQ(r.station, "s01");
      EXPECT_GT(r.absolute_depression_sigma_deg, 0.0) << r.camera_id;
    }
  }
  // Restart: the store opened again, a new measurer; the next patrol (snow ice now, the heads off
  // by other errors) registers to the stored keyframes. (Not the fog epoch: its frames do not
  // register to a clear keyframe, and are fitted to the shoreline instead.)
  Store store(cfg_.storage.database);
  for (const auto& r : first) {
    const auto again = store.Reference(r.station, r.camera_id);
    ASSERT_TRUE(again.has_value());
    EXPECT_DOUBLE_EQ(again->azimuth_deg, r.azimuth_deg);
    EXPECT_DOUBLE_EQ(again->depression_deg, r.depression_deg);
    EXPECT_EQ(FormatIso(again->time), FormatIso(r.time));
  }
  auto measurer = MakeStationMeasurer(cfg_, &store);
  const IceMeasurement m = measurer->Measure({Station(2, -0.04, 0.03)}, cfg_);
  for (const auto& c : cfg_.cameras) {
    const nlohmann::json& s = Stats(m, c.id);
    EXPECT_TRUE(s.at("keyframe").get<bool>()) << c.id << ": " << s.dump();
    ASSERT_TRUE(s.contains("registration")) << c.id;
    EXPECT_TRUE(s["registration"]["accepted"].get<bool>()) << c.id << ": " << s.dump();
  }
  for (const auto& r : store.ReferenceList()) {
    EXPECT_GT(r.quality, 0.85) << r.camera_id << " keeps its registration quality";
    EXPECT_EQ(r.poor_patrols, 0) << r.camera_id;
  }

  const StationMeasurer::LearntCounts n = measurer->ForgetLearnt();
  EXPECT_EQ(n.references, 2);
  EXPECT_TRUE(store.ReferenceList().empty());
  const IceMeasurement after = measurer->Measure({Station(2, 0.02, 0.01)}, cfg_);
  for (const auto& c : cfg_.cameras) EXPECT_FALSE(Stats(after, c.id).at("keyframe").get<bool>());
  EXPECT_EQ(store.ReferenceList().size(), 2u) << "built again";
}

}  // namespace
}  // namespace icewatch::daemon
