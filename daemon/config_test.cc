#include "daemon/config.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace icewatch::daemon {
namespace {

const char* kGood = R"({
  "format": "icewatchd-config/1",
  "site": {"origin": {"lat_deg": 41.2, "lon_deg": 116.6, "h_m": 1450},
           "surface": {"up_m": 0.0},
           "shoreline_enu": [[0,0],[100,0],[100,50],[0,50]]},
  "cameras": [
    {"id": "a", "driver": "fake", "position": {"enu": [0, -10, 8]},
     "lens": {"width_px": 1920, "height_px": 1080, "pixel_um": 2.9,
              "zoom_curve_mm": [[0, 4.8], [1, 120]]}},
    {"id": "b", "driver": "onvif", "url": "http://127.0.0.1:1/onvif", "password_file": "b.pass",
     "position": {"wgs84": {"lat_deg": 41.2001, "lon_deg": 116.6, "h_m": 1458}},
     "lens": {"width_px": 1920, "height_px": 1080, "pixel_um": 2.9,
              "zoom_curve_mm": [[0, 4.8], [1, 120]]}}],
  "patrols": [{"name": "hourly", "schedule": {"interval_s": 3600, "times_of_day": ["06:30"]},
               "stations": [{"name": "s1", "cameras": {"a": {"pan_deg": 10, "tilt_deg": 20, "zoom": 0.1},
                                                       "b": {"preset": "3"}}}]}],
  "storage": {"database": "icewatch.db", "image_dir": "images"},
  "api": {"port": 0}
})";

TEST(DaemonConfigTest, ParsesGoodConfig) {
  std::vector<ConfigIssue> issues;
  Config cfg = ParseConfig(kGood, "good.json", "/etc/icewatch", &issues);
  ASSERT_TRUE(issues.empty()) << issues[0].ToString();
  ASSERT_EQ(cfg.cameras.size(), 2u);
  EXPECT_EQ(cfg.cameras[1].password_file, "/etc/icewatch/b.pass");
  EXPECT_NEAR(cfg.cameras[1].position_enu.y(), 11.1, 0.2);  // 0.0001 deg of latitude
  EXPECT_NEAR(cfg.cameras[1].position_enu.z(), 8.0, 0.01);
  EXPECT_NEAR(cfg.site.reservoir_area_m2, 5000.0, 1e-9);
  EXPECT_EQ(cfg.patrols[0].schedule.times_of_day_min, std::vector<int>{390});
  EXPECT_EQ(cfg.patrols[0].stations[0].targets.at("b").preset, "3");
  EXPECT_EQ(cfg.storage.database, "/etc/icewatch/icewatch.db");
  EXPECT_EQ(cfg.api.bind, "127.0.0.1");
}

TEST(DaemonConfigTest, CollectsEveryErrorWithPathValueAndExpectation) {
  nlohmann::json j = nlohmann::json::parse(kGood);
  j["cameras"][0]["lens"]["pixel_um"] = "wide";
  j["cameras"][1]["password"] = "hunter2";
  j["cameras"][1]["id"] = "a";
  j["patrols"][0]["schedule"]["times_of_day"][0] = "25:00";
  j["patrols"][0]["stations"][0]["cameras"]["c"] = {{"preset", "1"}};
  j["api"]["port"] = 70000;
  j["api"]["bnid"] = "0.0.0.0";
  std::vector<ConfigIssue> issues;
  ParseConfig(j.dump(), "bad.json", "", &issues);
  std::string all;
  for (const auto& i : issues) all += i.ToString() + "\n";
  EXPECT_EQ(issues.size(), 8u) << all;  // the renamed camera also orphans a station target
  EXPECT_NE(all.find("$.cameras[0].lens.pixel_um: got \"wide\", expected a number"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("$.cameras[1].id: got \"a\", expected a unique camera id"), std::string::npos)
      << all;
  EXPECT_NE(all.find("$.patrols[0].schedule.times_of_day[0]: got \"25:00\""), std::string::npos)
      << all;
  EXPECT_NE(all.find("$.patrols[0].stations[0].cameras.c"), std::string::npos) << all;
  EXPECT_NE(all.find("$.api.port: got 70000, expected an integer in [0, 65535]"), std::string::npos)
      << all;
  EXPECT_NE(all.find("$.api.bnid"), std::string::npos) << all;
  EXPECT_NE(all.find("$.cameras[1].password"), std::string::npos) << all;
  EXPECT_EQ(all.find("hunter2"), std::string::npos) << "secret leaked: " << all;
}

TEST(DaemonConfigTest, ReportsMissingSectionsAndBadJson) {
  std::vector<ConfigIssue> issues;
  ParseConfig("{}", "empty.json", "", &issues);
  ASSERT_EQ(issues.size(), 4u);  // site, cameras, patrols, storage
  EXPECT_EQ(issues[0].path, "$.site");
  issues.clear();
  ParseConfig("{\"site\": ", "trunc.json", "", &issues);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].expected.find("valid JSON"), std::string::npos);
}

TEST(DaemonConfigTest, ClockwiseShorelineIsRejected) {
  nlohmann::json j = nlohmann::json::parse(kGood);
  j["site"]["shoreline_enu"] = {{0, 0}, {0, 50}, {100, 50}, {100, 0}};
  std::vector<ConfigIssue> issues;
  ParseConfig(j.dump(), "cw.json", "", &issues);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].path, "$.site.shoreline_enu");
}

}  // namespace
}  // namespace icewatch::daemon

namespace icewatch::daemon {
namespace {

TEST(DaemonConfigTest, ShippedConfigsAreValid) {
  setenv("STATE_DIRECTORY", "/var/lib/icewatch", 1);
  setenv("CREDENTIALS_DIRECTORY", "/run/credentials/icewatchd.service", 1);
  for (const char* name : {"icewatch.example.json", "demo.json"}) {
    const std::string path = std::string(ICEWATCH_SOURCE_DIR) + "/config/" + name;
    try {
      Config cfg = LoadConfig(path);
      EXPECT_EQ(cfg.cameras.size(), 2u) << name;
    } catch (const ConfigError& e) {
      ADD_FAILURE() << e.what();
    }
  }
  Config ex = LoadConfig(std::string(ICEWATCH_SOURCE_DIR) + "/config/icewatch.example.json");
  EXPECT_EQ(ex.storage.database, "/var/lib/icewatch/icewatch.db");
  EXPECT_EQ(ex.api.token_file, "/run/credentials/icewatchd.service/api-token");
  // The WGS84 camera position lands near the ENU one the scenario gives (-90, -125, 8.24).
  EXPECT_NEAR(ex.cameras[0].position_enu.x(), -90, 1.0);
  EXPECT_NEAR(ex.cameras[0].position_enu.y(), -125, 1.0);
  EXPECT_NEAR(ex.cameras[0].position_enu.z(), 8.24, 0.1);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The object keys present in j, as paths with array indices written "[]" ('_' comments skipped).
void CollectKeys(const nlohmann::json& j, const std::string& path, std::set<std::string>* out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!it.key().empty() && it.key()[0] == '_') continue;
      out->insert(path + "." + it.key());
      CollectKeys(it.value(), path + "." + it.key(), out);
    }
  } else if (j.is_array()) {
    for (const auto& e : j) CollectKeys(e, path + "[]", out);
  }
}

// config/icewatch.example.json documents every key: it parses cleanly, every key the parser
// accepts (at every object the example has) appears in it, and every key's name appears in
// config/README.md's table.
TEST(DaemonConfigTest, ExampleConfigHasEveryKeyTheParserAccepts) {
  setenv("STATE_DIRECTORY", "/var/lib/icewatch", 1);
  setenv("CREDENTIALS_DIRECTORY", "/run/credentials/icewatchd.service", 1);
  const std::string path = std::string(ICEWATCH_SOURCE_DIR) + "/config/icewatch.example.json";
  const std::string text = ReadText(path);
  ASSERT_FALSE(text.empty()) << path;
  std::vector<ConfigIssue> issues;
  std::set<std::string> known;
  ParseConfig(text, path, "/etc/icewatch", &issues, &known);
  for (const auto& i : issues) ADD_FAILURE() << path << ": " << i.ToString();
  std::set<std::string> present;
  CollectKeys(nlohmann::json::parse(text), "$", &present);
  // A sanity floor: the recording must see the nested objects, not just the top level.
  EXPECT_GT(known.size(), 80u);
  EXPECT_TRUE(known.count("$.cameras[].timeouts.frozen_s"));
  const std::string readme = ReadText(std::string(ICEWATCH_SOURCE_DIR) + "/config/README.md");
  ASSERT_FALSE(readme.empty());
  // Accepted only to be refused with "no inline password" (and never echoed).
  known.erase("$.cameras[].password");
  for (const auto& k : known) {
    EXPECT_TRUE(present.count(k)) << k << " is accepted by the parser but missing from " << path;
    const std::string leaf = k.substr(k.rfind('.') + 1);
    EXPECT_NE(readme.find(leaf), std::string::npos)
        << k << ": " << leaf << " not documented in config/README.md";
  }
}

}  // namespace
}  // namespace icewatch::daemon
