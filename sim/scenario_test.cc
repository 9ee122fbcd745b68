#include "sim/scenario.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace icewatch::sim {
namespace {

const std::string kPath = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

nlohmann::json Doc() {
  std::ifstream in(kPath);
  return nlohmann::json::parse(in);
}

// The message of the ScenarioError a broken copy raises ("" if it parses).
std::string ErrorOf(const nlohmann::json& doc) {
  try {
    ParseScenario(doc.dump(), "reservoir-a.json");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioTest, LoadsTheSharedScenario) {
  const Scenario s = LoadScenario(kPath);
  EXPECT_EQ(s.name, "reservoir-a");
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.cameras[1].id, "cam-east");
  EXPECT_DOUBLE_EQ(s.cameras[0].enu.z(), 8.24);
  EXPECT_DOUBLE_EQ(s.cameras[0].truth.focal_scale, 1.012);
  EXPECT_DOUBLE_EQ(s.cameras[1].truth.principal_offset_px.y(), 2.4);
  EXPECT_DOUBLE_EQ(s.cameras[0].ptz.tilt_min_deg, -5.0);
  EXPECT_DOUBLE_EQ(s.cameras[0].ptz.tilt_max_deg, 90.0);
  EXPECT_EQ(s.cameras[0].seed, 11u);
  EXPECT_EQ(s.cameras[0].lens.zoom_curve_mm.size(), 6u);
  EXPECT_NEAR(Interpolate(s.cameras[0].lens.zoom_curve_mm, 0.05), 7.2, 1e-12);
  EXPECT_NEAR(Interpolate(s.cameras[0].lens.k1, 0.5), -0.05 * 2.0 / 3.0, 1e-12);
  EXPECT_EQ(s.gcps.size(), 7u);
  EXPECT_EQ(s.landmarks.size(), 9u);
  EXPECT_EQ(s.reservoir.size(), 13u);
  ASSERT_TRUE(s.reservoir_area_m2.has_value());
  ASSERT_EQ(s.ice.size(), 6u);
  for (std::size_t i = 1; i < s.ice.size(); ++i) EXPECT_LT(s.ice[i - 1].from, s.ice[i].from);
  EXPECT_EQ(s.ice[2].surface, IceSurface::kSnow);
  // Per-epoch overrides on top of the scenario's appearance.
  EXPECT_DOUBLE_EQ(s.ice[3].appearance.fog_visibility_m, 900.0);
  EXPECT_DOUBLE_EQ(s.ice[2].appearance.fog_visibility_m, 5000.0);
  EXPECT_TRUE(s.ice[4].appearance.glare);
  EXPECT_DOUBLE_EQ(s.ice[4].appearance.sun_elevation_deg, 8.0);
  EXPECT_EQ(s.ice[4].appearance.jpeg_quality, 85);
  EXPECT_FALSE(s.ice[1].polygons.empty());
  EXPECT_NEAR(s.ice[1].truth_area_m2, 15947.2, 1e-9);
}

TEST(ScenarioTest, IceAtPicksTheEpochInForce) {
  const Scenario s = LoadScenario(kPath);
  EXPECT_EQ(s.IceAt(ParseIsoTime("2026-11-01T00:00:00Z")), nullptr);
  EXPECT_EQ(s.IceAt(ParseIsoTime("2026-12-05T00:00:00Z")), &s.ice[1]);
  EXPECT_EQ(s.IceAt(ParseIsoTime("2026-12-19T23:59:59Z")), &s.ice[1]);
  EXPECT_EQ(s.IceAt(ParseIsoTime("2030-01-01T00:00:00Z")), &s.ice[5]);
  EXPECT_EQ(s.FindCamera("cam-east"), &s.cameras[1]);
  EXPECT_EQ(s.FindCamera("nope"), nullptr);
}

TEST(ScenarioTest, ErrorsNameTheJsonPath) {
  auto doc = Doc();
  doc["cameras"][1]["lens"]["zoom_curve_mm"][2][0] = "x";
  EXPECT_EQ(ErrorOf(doc),
            "reservoir-a.json: $.cameras[1].lens.zoom_curve_mm[2][0]: expected a number, got \"x\"");

  doc = Doc();
  doc["cameras"][0]["ptz"].erase("settle_s");
  EXPECT_EQ(ErrorOf(doc), "reservoir-a.json: $.cameras[0].ptz.settle_s: missing");

  doc = Doc();
  doc["ice"][1]["surface"] = "slushy";
  EXPECT_NE(ErrorOf(doc).find("$.ice[1].surface: expected \"clear\", \"grey\" or \"snow\""),
            std::string::npos);

  doc = Doc();
  doc["ice"][2]["from"] = "yesterday";
  EXPECT_NE(ErrorOf(doc).find("$.ice[2].from: expected an ISO 8601"), std::string::npos);

  doc = Doc();
  doc["cameras"][0]["enu"] = {1, 2};
  EXPECT_NE(ErrorOf(doc).find("$.cameras[0].enu: expected [e, n, up]"), std::string::npos);

  doc = Doc();
  doc["cameras"][0]["lens"]["zoom_curve_mm"][3][0] = 0.05;  // not increasing
  EXPECT_NE(ErrorOf(doc).find("$.cameras[0].lens.zoom_curve_mm[3][0]: x must increase"),
            std::string::npos);

  doc = Doc();
  doc["appearance"]["jpeg_quality"] = 0;
  EXPECT_NE(ErrorOf(doc).find("$.appearance.jpeg_quality: expected an integer in [1, 100]"),
            std::string::npos);

  doc = Doc();
  doc["ice"][3]["appearance"]["glare"] = "yes";
  EXPECT_NE(ErrorOf(doc).find("$.ice[3].appearance.glare: expected true or false"),
            std::string::npos);

  doc = Doc();
  doc["ice"][1]["polygons"][0][0] = {{0, 0}, {1, 1}};
  EXPECT_NE(ErrorOf(doc).find("$.ice[1].polygons[0][0]: expected at least 3 elements"),
            std::string::npos);

  doc = Doc();
  doc["cameras"][1]["id"] = "cam-west";
  EXPECT_NE(ErrorOf(doc).find("$.cameras[1].id: duplicate camera id"), std::string::npos);

  doc = Doc();
  doc["format"] = "icewatch-scenario/2";
  EXPECT_NE(ErrorOf(doc).find("$.format: expected \"icewatch-scenario/1\""), std::string::npos);

  doc = Doc();
  doc["cameras"][0]["ptz"]["tilt_range_deg"] = {10, 5};
  EXPECT_NE(ErrorOf(doc).find("$.cameras[0].ptz.tilt_range_deg: expected [min, max]"),
            std::string::npos);

  EXPECT_NE(ErrorOf(nlohmann::json::array()).find("$: expected an object"), std::string::npos);
  try {
    ParseScenario("{ not json", "broken.json");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json: not valid JSON"), std::string::npos);
  }
}

TEST(ScenarioTest, UnknownFieldsIgnoredAndIceSorted) {
  auto doc = Doc();
  doc["future_field"] = {{"x", 1}};
  doc["cameras"][0]["vendor"] = "acme";
  std::swap(doc["ice"][0], doc["ice"][4]);
  doc["ice"][2].erase("appearance");  // optional per epoch
  EXPECT_EQ(ErrorOf(doc), "");
  const Scenario s = ParseScenario(doc.dump(), "x.json");
  for (std::size_t i = 1; i < s.ice.size(); ++i) EXPECT_LT(s.ice[i - 1].from, s.ice[i].from);
  EXPECT_EQ(s.ice[0].from_iso, "2026-11-25T00:00:00Z");
}

TEST(ScenarioTest, LoadScenarioNamesTheFile) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("icewatch_scenario_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = (dir / "broken.json").string();
  auto doc = Doc();
  doc["gcps"][3]["enu"][1] = nullptr;
  std::ofstream(path) << doc.dump();
  try {
    LoadScenario(path);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": $.gcps[3].enu[1]: expected a number, got null");
  }
  try {
    LoadScenario((dir / "missing.json").string());
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json: cannot open"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST(ScenarioTest, IsoTimes) {
  using namespace std::chrono;
  const auto t = ParseIsoTime("2026-12-05T00:00:00Z");
  EXPECT_EQ(duration_cast<seconds>(t.time_since_epoch()).count(), 1796428800);
  EXPECT_EQ(FormatIsoTime(t), "2026-12-05T00:00:00Z");
  EXPECT_EQ(FormatIsoTime(ParseIsoTime("2027-02-28T13:45:07.250Z")), "2027-02-28T13:45:07.250Z");
  EXPECT_EQ(ParseIsoTime("2026-12-05T02:00:00+02:00"), t);
  EXPECT_EQ(ParseIsoTime("2026-12-04T19:30:00-04:30"), t);
  EXPECT_THROW(ParseIsoTime("2026-13-05T00:00:00Z"), std::invalid_argument);
  EXPECT_THROW(ParseIsoTime("2026-12-05 00:00:00"), std::invalid_argument);
  EXPECT_THROW(ParseIsoTime("2026-12-05T00:00:00"), std::invalid_argument);
  EXPECT_THROW(ParseIsoTime(""), std::invalid_argument);
}

}  // namespace
}  // namespace icewatch::sim
