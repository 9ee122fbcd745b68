// The daemon's reference keyframes (issue 20): encoding, the rules for using a stored one, and,
// against the simulator, that the first patrol stores one per station and camera, a restart
// (the store opened again, a new measurer) registers the next patrol's frames to the same
// keyframe, and forgetting them makes the next patrol build them again. The open-water
// appearance references (issue 18): their serialisation, and against the simulator that only a
// declared patrol records them and that they decide a dull one-class frame after a restart; and,
// through the REST API and SQLite, that a declared patrol is served as open water with the
// declaration's provenance while the next one is measured with the references.
#include "daemon/reference_keyframes.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>

// Eigen before httplib: <resolv.h> (via httplib) defines _res, an Eigen parameter name.
// clang-format off
#include <Eigen/Core>
#include <httplib.h>
// clang-format on

#include "daemon/api_service.h"
#include "daemon/patrol_runner.h"
#include "daemon/rest_server.h"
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

TEST(DaemonReferenceTest, AppearanceStatsRoundTripAndBadOnesNameTheField) {
  measure::SurfaceStats w;
  w.pixels = 123456;
  w.l = 41.25;
  w.l_spread = 3.5;
  w.a = -2.75;
  w.b = -6.125;
  w.texture = 1.625;
  AppearanceRecord r;
  r.station = "s05";
  r.camera_id = "cam-east";
  r.stats_json = AppearanceStatsToJson(w);
  r.frames = 4;
  const measure::AppearanceReference back = AppearanceReferenceOf(r);
  EXPECT_EQ(back.frames, 4);
  EXPECT_EQ(back.open_water.pixels, 123456);
  EXPECT_DOUBLE_EQ(back.open_water.l, 41.25);
  EXPECT_DOUBLE_EQ(back.open_water.l_spread, 3.5);
  EXPECT_DOUBLE_EQ(back.open_water.a, -2.75);
  EXPECT_DOUBLE_EQ(back.open_water.b, -6.125);
  EXPECT_DOUBLE_EQ(back.open_water.texture, 1.625);
  for (const auto& [json, field] : std::vector<std::pair<std::string, std::string>>{
           {"[]", "stats_json"},
           {R"({"pixels":5,"l":1,"l_spread":1,"a":0,"b":"x","texture":1})", "stats_json.b"},
           {R"({"pixels":5,"l":1,"l_spread":1,"a":0,"b":0})", "stats_json.texture"},
           {R"({"pixels":0,"l":1,"l_spread":1,"a":0,"b":0,"texture":1})", "stats_json.pixels"}}) {
    r.stats_json = json;
    try {
      AppearanceStatsFromJson(r);
      ADD_FAILURE() << json << ": no error";
    } catch (const std::invalid_argument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("s05"), std::string::npos) << m;
      EXPECT_NE(m.find("cam-east"), std::string::npos) << m;
      EXPECT_NE(m.find(field + ":"), std::string::npos) << m << " should name " << field;
    }
  }
}

// The open-water reference of a station serves only the pose it was recorded at (a re-planned
// station is another view), with the keyframes' tolerances.
TEST(DaemonReferenceTest, APoseMatchesWithinThePolicy) {
  const ReferencePolicy p;
  std::string why;
  EXPECT_TRUE(PoseMatches({179.8, 5.0, 0.3}, {-179.9, 5.4, 0.305}, p, &why)) << why;
  EXPECT_FALSE(PoseMatches({179.8, 5.0, 0.3}, {179.8, 4.3, 0.3}, p, &why));
  EXPECT_NE(why.find("pose moved"), std::string::npos) << why;
  EXPECT_FALSE(PoseMatches({179.8, 5.0, 0.3}, {179.8, 5.0, 0.32}, p, &why));
  EXPECT_NE(why.find("zoom"), std::string::npos) << why;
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

  // Renders epoch `epoch` from now on with `change` applied to its appearance and another
  // sensor-noise seed (a later patrol's frames are never the same pixels).
  void Restyle(int epoch, const std::function<void(sim::Appearance&)>& change, unsigned seed) {
    change(scenario_->ice.at(epoch).appearance);
    sim::RenderOptions ro;
    ro.noise_seed = seed;
    ro.truth_mask = false;
    renderer_ = std::make_unique<sim::Renderer>(*scenario_, ro);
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

// Dull grey open water under an overcast sky, dimly lit: no colour, no snow around it, not
// bright: without a reference the segmentation says "undecided" (the map leaves it unobserved).
void DullOpenWater(sim::Appearance& a) {
  a.sky = sim::SkyKind::kOvercast;
  a.water_bgr = Eigen::Vector3f(80, 82, 80);
  a.light = 0.7;
}

std::string Decision(const nlohmann::json& s) { return s.at("decision").get<std::string>(); }

// Site memory (issue 18): nothing is recorded without the operator's open-water declaration; a
// declared patrol records each camera's reference with its patrol run; after a restart the
// station's dull one-class frame, undecided without the reference, is decided water with it;
// and the references and the reset reach the next patrol.
TEST_F(DaemonReferenceSimTest, OpenWaterReferencesAreRecordedOnlyWhenDeclaredAndDecideDullWater) {
  Restyle(0, DullOpenWater, 5);
  {
    Store store(cfg_.storage.database);
    auto measurer = MakeStationMeasurer(cfg_, &store);
    const IceMeasurement m = measurer->Measure({Station(0, 0.01, -0.01)}, cfg_);
    for (const auto& c : cfg_.cameras) {
      const nlohmann::json& s = Stats(m, c.id);
      EXPECT_NE(Decision(s).find("undecided"), std::string::npos) << c.id << ": " << s.dump();
      EXPECT_FALSE(s.at("open_water_reference").get<bool>()) << c.id;
    }
    EXPECT_TRUE(store.AppearanceList().empty()) << "undeclared: the segmentation's own guess "
                                                   "is never recorded";
    EXPECT_EQ(m.coverage, 0.0) << "undecided views leave the reservoir unobserved";

    // The operator declares open water; the runner begins the patrol's run, then measures.
    OpenWaterDeclaration d;
    d.declared = Clock::now();
    d.expires = d.declared + std::chrono::hours(24);
    d.patrols = 1;
    const std::int64_t id = store.DeclareOpenWater(d);
    const std::int64_t run = store.BeginPatrolRun("autumn", "api", Clock::now());
    measurer->Measure({Station(0, -0.02, 0.01)}, cfg_);
    const auto refs = store.AppearanceList();
    ASSERT_EQ(refs.size(), 2u) << "one reference per camera of the station";
    for (const auto& r : refs) {
      EXPECT_EQ(r.station, "s01");
      EXPECT_EQ(r.frames, 1);
      EXPECT_EQ(r.declaration_id, id);
      EXPECT_EQ(r.patrol_run_id, run);
      EXPECT_EQ(r.patrol, "autumn");
      const measure::SurfaceStats w = AppearanceStatsFromJson(r);
      EXPECT_GT(w.pixels, 1000) << r.camera_id;
      EXPECT_NEAR(w.l, 49.0, 6.0) << r.camera_id << ": the dull water's L*";
    }
    EXPECT_FALSE(store.ActiveOpenWater(Clock::now()).has_value()) << "its one patrol is done";
    store.FinishPatrolRun({run, "autumn", "api", {}, Clock::now(), "ok", 1, 0, 1.0, ""});
    measurer->Measure({Station(0, 0.0, 0.0)}, cfg_);
    EXPECT_EQ(store.AppearanceList().at(0).frames, 1) << "the declaration ended: nothing folded";
  }

  // Restart: another patrol's frames of the same dull water (other noise, other pointing errors).
  Restyle(0, DullOpenWater, 9);
  Store store(cfg_.storage.database);
  auto measurer = MakeStationMeasurer(cfg_, &store);
  const IceMeasurement m = measurer->Measure({Station(0, 0.02, 0.02)}, cfg_);
  for (const auto& c : cfg_.cameras) {
    const nlohmann::json& s = Stats(m, c.id);
    EXPECT_TRUE(s.at("open_water_reference").get<bool>()) << c.id;
    EXPECT_NE(Decision(s).find("open-water reference"), std::string::npos)
        << c.id << ": " << s.dump();
    EXPECT_EQ(Decision(s).substr(Decision(s).size() - 5), "water") << c.id << ": " << s.dump();
    EXPECT_EQ(s.at("ice_pixels").get<long>(), 0) << c.id;
    EXPECT_GT(s.at("water_pixels").get<long>(), 1000) << c.id << ": decided, not unobserved";
  }
  EXPECT_GT(m.coverage, 0.3) << "the station's views now observe open water";
  ASSERT_TRUE(m.observed_ice_m2.has_value());
  EXPECT_LT(*m.observed_ice_m2, 50.0);

  // A second declaration of two patrols folds two more frames into each reference.
  OpenWaterDeclaration d;
  d.declared = Clock::now();
  d.expires = d.declared + std::chrono::hours(1);
  d.patrols = 2;
  store.DeclareOpenWater(d);
  const auto before = store.AppearanceList();
  measurer->Measure({Station(0, 0.0, 0.01)}, cfg_);
  measurer->Measure({Station(0, 0.01, 0.0)}, cfg_);
  const auto after = store.AppearanceList();
  ASSERT_EQ(after.size(), 2u);
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_EQ(after[i].frames, 3) << after[i].camera_id;
    EXPECT_EQ(after[i].recorded, before[i].recorded) << "first frame's time kept";
    EXPECT_GE(after[i].updated, before[i].updated);
  }

  // Reset: the next patrol is undecided again.
  EXPECT_EQ(store.DeleteAppearance().first, 2);
  const IceMeasurement reset = measurer->Measure({Station(0, 0.0, 0.0)}, cfg_);
  for (const auto& c : cfg_.cameras) {
    const nlohmann::json& s = Stats(reset, c.id);
    EXPECT_FALSE(s.at("open_water_reference").get<bool>()) << c.id;
    EXPECT_NE(Decision(s).find("undecided"), std::string::npos) << c.id << ": " << s.dump();
  }
}

// The REST routes this test uses need no running daemon: no cameras, no patrols.
class IdleRuntime : public RuntimeView {
 public:
  std::vector<CameraView> Cameras() override { return {}; }
  std::vector<PatrolView> Patrols() override { return {}; }
  TriggerResult TriggerPatrol(const std::string&) override { return TriggerResult::kUnknown; }
  ForgetResult ForgetLearnt() override { return {}; }
};

// What the patrol runner does with a patrol's measurement: its run, its row and boundary.
std::int64_t StorePatrol(Store* store, const Config& cfg, const IceMeasurement& m,
                         std::int64_t run) {
  MeasurementRecord rec = MeasurementRecordOf(m, cfg, "autumn", run, Clock::now());
  rec.stations_ok = rec.stations_total = 1;
  const std::int64_t id =
      store->InsertMeasurement(rec, MeasurementGeoJson(m, cfg, "autumn", rec.time), {});
  store->FinishPatrolRun({run, "autumn", "api", {}, Clock::now(), "ok", 1, 0, 1.0, ""});
  return id;
}

nlohmann::json GetJson(httplib::Client* c, const std::string& path) {
  const auto r = c->Get(path);
  if (!r || r->status != 200) {
    throw std::runtime_error("GET " + path + ": " + (r ? std::to_string(r->status) : "no answer"));
  }
  return nlohmann::json::parse(r->body);
}

// Issue 20: the operator declares open water over HTTP; the patrol that records the references
// is served as open water (0 m2, sigma 0, no polygons, the declaration's id, note and patrol
// number), though its frames judged without references read ice (kept as measured_area_m2);
// the next patrol, after the declaration's one patrol, is measured, its frames judged with the
// references just recorded; both rows keep their provenance in the history.
// Open water as bright and neutral as grey ice under an overcast sky: without a reference the
// segmentation reads the one-class frames as ice (as cam-east's open-water frames of
// reservoir-a's first epoch in the daemon's season, bench/ACCURACY_NOTES.md finding 31).
void IceGreyOpenWater(sim::Appearance& a) {
  a.sky = sim::SkyKind::kOvercast;
  a.water_bgr = Eigen::Vector3f(150, 152, 148);
}

TEST_F(DaemonReferenceSimTest, ADeclaredPatrolIsServedAsOpenWaterWithItsProvenance) {
  Restyle(0, IceGreyOpenWater, 5);
  Store store(cfg_.storage.database);
  Metrics metrics;
  IdleRuntime runtime;
  ApiService service(&store, &runtime, &metrics);
  service.SetToken("decl-token");
  RestServer server(&service, &metrics);
  httplib::Client http("127.0.0.1", server.Start("127.0.0.1", 0));
  const auto posted =
      http.Post("/api/v1/references/open-water", {{"Authorization", "Bearer decl-token"}},
                R"({"patrols": 1, "note": "autumn: open, calm"})", "application/json");
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 202) << posted->body;
  const std::int64_t declaration =
      nlohmann::json::parse(posted->body).at("declaration").at("id").get<std::int64_t>();

  auto measurer = MakeStationMeasurer(cfg_, &store);
  const std::int64_t first =
      StorePatrol(&store, cfg_, measurer->Measure({Station(0, 0.01, -0.01)}, cfg_),
                  store.BeginPatrolRun("autumn", "api", Clock::now()));
  const nlohmann::json latest = GetJson(&http, "/api/v1/ice/latest");
  EXPECT_EQ(latest.at("id").get<std::int64_t>(), first);
  EXPECT_EQ(latest.at("area_m2").get<double>(), 0.0) << latest.dump();
  EXPECT_EQ(latest.at("area_sigma_m2").get<double>(), 0.0);
  EXPECT_EQ(latest.at("ice_fraction").get<double>(), 0.0);
  EXPECT_EQ(latest.at("observed_ice_m2").get<double>(), 0.0);
  EXPECT_EQ(latest.at("estimated_ice_m2").get<double>(), 0.0);
  EXPECT_EQ(latest.at("method"), "declared-open-water");
  EXPECT_GT(latest.at("coverage").get<double>(), 0.0) << "coverage is still what was seen";
  const nlohmann::json& provenance = latest.at("open_water_declaration");
  ASSERT_TRUE(provenance.is_object()) << latest.dump();
  EXPECT_EQ(provenance.at("id").get<std::int64_t>(), declaration);
  EXPECT_EQ(provenance.at("note"), "autumn: open, calm");
  EXPECT_EQ(provenance.at("patrol").get<int>(), 1);
  EXPECT_EQ(provenance.at("patrols").get<int>(), 1);
  EXPECT_TRUE(provenance.at("declared").is_string());
  const nlohmann::json boundary = GetJson(&http, latest.at("boundary_url").get<std::string>());
  EXPECT_TRUE(boundary.at("features").empty()) << "no ice polygons";
  const nlohmann::json& props = boundary.at("properties");
  EXPECT_EQ(props.at("open_water_declaration").at("id").get<std::int64_t>(), declaration);
  // The premise: without references this open water reads as ice (a camera's bright, neutral
  // one-class frame), which is what the declaration must not serve.
  const double measured = props.at("uncertainty").at("measured_area_m2").get<double>();
  EXPECT_GT(measured, 100.0) << props.dump();
  EXPECT_EQ(store.AppearanceList().size(), 2u) << "the declared patrol recorded the references";
  EXPECT_FALSE(store.ActiveOpenWater(Clock::now()).has_value());

  // The next patrol is measured: its one-class frames judged with the references.
  Restyle(
      0, [](sim::Appearance&) {}, 9);  // another patrol's noise
  const IceMeasurement next = measurer->Measure({Station(0, -0.02, 0.01)}, cfg_);
  for (const auto& c : cfg_.cameras) {
    EXPECT_TRUE(Stats(next, c.id).at("open_water_reference").get<bool>()) << c.id;
  }
  const std::int64_t second =
      StorePatrol(&store, cfg_, next, store.BeginPatrolRun("autumn", "api", Clock::now()));
  const nlohmann::json measured_row = GetJson(&http, "/api/v1/ice/latest");
  EXPECT_EQ(measured_row.at("id").get<std::int64_t>(), second);
  EXPECT_EQ(measured_row.at("method"), "stereo");
  EXPECT_TRUE(measured_row.at("open_water_declaration").is_null());
  EXPECT_LT(measured_row.at("area_m2").get<double>(), 0.1 * measured)
      << "judged with the references: " << measured_row.dump();

  // The history keeps each row's provenance (schema 5), after a restart of the store too.
  server.Stop();
  Store reopened(cfg_.storage.database);
  const auto rows = reopened.History(std::nullopt, std::nullopt, 10);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows[0].open_water_declaration_id.has_value());
  ASSERT_TRUE(rows[1].open_water_declaration_id.has_value());
  EXPECT_EQ(*rows[1].open_water_declaration_id, declaration);
  EXPECT_EQ(rows[1].open_water_note, "autumn: open, calm");
}

}  // namespace
}  // namespace icewatch::daemon
