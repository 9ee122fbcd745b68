// `icewatch commission` against icewatch-camsim over ONVIF + RTSP on loopback: the installer's
// command on the shared scenario and on the scenario with its heads turned to other pan zeros
// (camsim serves whatever scenario it is given; the commissioning side knows only the daemon's
// config). The test is a scorer: it reads the scenario truth to judge the solved mount.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "daemon/reference_keyframes.h"
#include "daemon/store.h"
#include "measure/calibration.h"
#include "tests/camsim_process.h"
#include "tests/e2e/daemon_process.h"

namespace icewatch {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr const char* kSceneTime = "2026-12-20T12:00:00Z";

std::string ReservoirA() { return std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json"; }

Json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return Json::parse(in);
}

std::string TestDir(const std::string& name) {
  const std::string dir = std::string(ICEWATCH_BIN_DIR) + "/../commission_test/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// reservoir-a with the cameras' truth mounts replaced.
std::string TurnedScenario(const std::string& dir, const std::vector<double>& pan_zero,
                           const std::vector<double>& tilt_offset) {
  Json s = ReadJson(ReservoirA());
  for (std::size_t i = 0; i < pan_zero.size(); ++i) {
    s["cameras"][i]["truth"]["pan_zero_azimuth_deg"] = pan_zero[i];
    s["cameras"][i]["truth"]["tilt_offset_deg"] = tilt_offset[i];
  }
  const std::string path = dir + "/scenario.json";
  std::ofstream(path) << s.dump(1);
  return path;
}

// config/demo.json pointed at this camsim; the calibration file in dir. The daemon's mapping
// (pan zero 0) is left as the demo has it: commissioning must not use it.
std::string WriteSiteConfig(const std::string& dir, const testing::CamsimProcess& camsim,
                            const std::function<void(Json&)>& edit = {}) {
  std::map<std::string, std::string> urls;
  for (const auto& c : camsim.cameras()) urls[c.id] = c.onvif;
  Json cfg = e2e::DemoSiteConfig(dir, urls, dir + "/calibration.json", 8, "commission-token-0123",
                                 testing::kCamsimPassword);
  if (edit) edit(cfg);
  const std::string path = dir + "/site.json";
  std::ofstream(path) << cfg.dump(2);
  return path;
}

struct IcewatchRun {
  int exit_code = -1;
  double seconds = 0.0;
  std::string stderr_text;
};

// Runs icewatch with args (stdout to dir/stdout.json, stderr to dir/stderr.txt); kill_after_s > 0
// sends SIGTERM then (an interruption).
IcewatchRun RunIcewatch(const std::string& dir, const std::vector<std::string>& args,
                double kill_after_s = 0.0) {
  std::vector<std::string> all = {std::string(ICEWATCH_BIN_DIR) + "/icewatch"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out = dir + "/stdout.json", err = dir + "/stderr.txt";
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    freopen(out.c_str(), "w", stdout);
    freopen(err.c_str(), "w", stderr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  IcewatchRun run;
  int status = 0;
  if (kill_after_s > 0.0) {
    while (waitpid(pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(kill_after_s)) {
        kill(pid, SIGTERM);
        waitpid(pid, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  } else {
    waitpid(pid, &status, 0);
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  std::ifstream in(err);
  run.stderr_text.assign(std::istreambuf_iterator<char>(in), {});
  return run;
}

// Both cameras calibrated, their pan zero and tilt offset within 3 standard errors (plus the
// 0.01 deg of the head's report resolution) of the truth, residuals at the head's pointing noise.
void ExpectCalibrated(const std::string& dir, const std::string& scenario_path) {
  const Json report = ReadJson(dir + "/out/report.json");
  const Json scenario = ReadJson(scenario_path);
  const Json cal = ReadJson(dir + "/calibration.json");
  ASSERT_EQ(cal.value("format", ""), "icewatch-calibration/1");
  for (const Json& cam : scenario["cameras"]) {
    const std::string id = cam["id"];
    SCOPED_TRACE(id);
    const Json& r = report["cameras"][id];
    ASSERT_EQ(r.value("status", ""), "ok") << r.dump(1);
    ASSERT_TRUE(cal["cameras"].contains(id));
    const measure::CameraCalibration c = measure::CalibrationFromJson(cal["cameras"][id], id);
    double se_pan = 0, se_tilt = 0;
    for (const Json& p : cal["cameras"][id]["parameters"]) {
      if (p["name"] == "pan_zero_azimuth_deg") se_pan = p["std_error"];
      if (p["name"] == "tilt_offset_deg") se_tilt = p["std_error"];
    }
    ASSERT_GT(se_pan, 0.0);
    ASSERT_GT(se_tilt, 0.0);
    const double truth_pan = cam["truth"]["pan_zero_azimuth_deg"];
    const double truth_tilt = cam["truth"]["tilt_offset_deg"];
    std::printf("%s: pan zero %.4f (truth %.4f) +- %.4f, tilt offset %.4f (truth %.4f) +- %.4f, "
                "rms %.3f deg %.2f px %.3f m, %d frames, %d sweep frames, %.0f s\n",
                id.c_str(), c.mount.pan_zero_azimuth_deg, truth_pan, se_pan,
                c.mount.tilt_offset_deg, truth_tilt, se_tilt, r["rms_deg"].get<double>(), c.rms_px,
                c.rms_m, r["frames"].get<int>(), r["sweep"]["frames_shot"].get<int>(),
                r["elapsed_s"].get<double>());
    EXPECT_NEAR(std::remainder(c.mount.pan_zero_azimuth_deg - truth_pan, 360.0), 0.0,
                3.0 * se_pan + 0.01);
    EXPECT_NEAR(c.mount.tilt_offset_deg, truth_tilt, 3.0 * se_tilt + 0.01);
    // Per-axis pointing noise of one frame (per-move error, half the backlash, wind sway).
    const double rep = cam["ptz"]["repeatability_deg"], bl = cam["ptz"]["backlash_deg"],
                 wind = cam["wind"]["jitter_deg"];
    const double sigma = std::sqrt(rep * rep + 0.25 * bl * bl + 0.5 * wind * wind);
    EXPECT_LT(r["rms_deg"].get<double>(), 1.5 * std::sqrt(2.0) * sigma);
    // Residuals per GCP in pixels and metres, for every GCP the camera saw.
    ASSERT_TRUE(r["per_gcp"].is_object());
    EXPECT_GE(r["per_gcp"].size(), 3u);
    for (const auto& [gcp, g] : r["per_gcp"].items()) {
      EXPECT_GT(g["rms_px"].get<double>(), 0.0) << gcp;
      EXPECT_GT(g["rms_m"].get<double>(), 0.0) << gcp;
    }
  }
}

class CommissionCamsimTest : public ::testing::Test {};

// Heads at pan zero 95 / 262 deg and tilt offsets of 1.2 deg: the first run is interrupted, the
// second resumes from the shots recorded and finishes.
TEST_F(CommissionCamsimTest, TurnedHeadsInterruptedAndResumed) {
  const std::string dir = TestDir("turned");
  const std::string scenario = TurnedScenario(dir, {95.0, 262.0}, {1.2, -1.2});
  testing::CamsimProcess camsim({"--scenario", scenario, "--time", kSceneTime, "--fps", "5"}, 60.0);
  const std::string config = WriteSiteConfig(dir, camsim);
  const IcewatchRun first = RunIcewatch(dir, {"commission", "--config", config, "--out", dir + "/out"}, 40.0);
  ASSERT_NE(first.exit_code, 0) << "finished before the interruption:\n" << first.stderr_text;
  const IcewatchRun second = RunIcewatch(dir, {"commission", "--config", config, "--out", dir + "/out"});
  std::printf("interrupted after %.0f s, resumed run %.0f s\n", first.seconds, second.seconds);
  ASSERT_EQ(second.exit_code, 0) << second.stderr_text;
  EXPECT_NE(second.stderr_text.find("resuming:"), std::string::npos) << second.stderr_text;
  const Json report = ReadJson(dir + "/out/report.json");
  int replayed = 0;
  for (const auto& [id, r] : report["cameras"].items()) {
    replayed += r["shots_replayed"].get<int>();
    EXPECT_GT(r["shots_taken"].get<int>(), 0) << id;
  }
  EXPECT_GT(replayed, 0);
  ExpectCalibrated(dir, scenario);
}

// The shared scenario in one go: the time of a full two-camera commissioning (target 5 min).
TEST_F(CommissionCamsimTest, ReservoirAWithinFiveMinutes) {
  const std::string dir = TestDir("reservoir-a");
  testing::CamsimProcess camsim({"--time", kSceneTime, "--fps", "5"}, 60.0);
  const std::string config = WriteSiteConfig(dir, camsim);
  const IcewatchRun run = RunIcewatch(dir, {"commission", "--config", config, "--out", dir + "/out"});
  std::printf("full two-camera commissioning: %.1f s\n", run.seconds);
  ASSERT_EQ(run.exit_code, 0) << run.stderr_text;
  ExpectCalibrated(dir, ReservoirA());
  EXPECT_LE(run.seconds, 300.0);
  // A rerun replays every shot: nothing moves, same file.
  const Json before = ReadJson(dir + "/calibration.json");
  const IcewatchRun again = RunIcewatch(dir, {"commission", "--config", config, "--out", dir + "/out"});
  ASSERT_EQ(again.exit_code, 0) << again.stderr_text;
  const Json report = ReadJson(dir + "/out/report.json");
  for (const auto& [id, r] : report["cameras"].items()) {
    EXPECT_EQ(r["shots_taken"].get<int>(), 0) << id;
    EXPECT_EQ(r["shots_replayed"].get<int>(), r["frames"].get<int>() + 0) << id;
  }
  EXPECT_EQ(ReadJson(dir + "/calibration.json")["cameras"], before["cameras"]);
}

// A head that never arrives: the camera fails with a message naming the cause; the other one is
// still calibrated and written.
TEST_F(CommissionCamsimTest, HeadThatNeverArrivesIsReported) {
  const std::string dir = TestDir("stuck");
  const std::string faults = dir + "/faults.json";
  std::ofstream(faults) << R"({"cam-east": {"never_reach": true}})";
  testing::CamsimProcess camsim(
      {"--time", kSceneTime, "--fps", "5", "--faults", faults}, 60.0);
  const std::string config = WriteSiteConfig(dir, camsim, [](Json& cfg) {
    for (auto& cam : cfg["cameras"]) cam["timeouts"]["move_s"] = 3;
  });
  const IcewatchRun run = RunIcewatch(dir, {"commission", "--config", config, "--out", dir + "/out",
                                    "--cameras", "cam-east"});
  EXPECT_EQ(run.exit_code, 1) << run.stderr_text;
  EXPECT_NE(run.stderr_text.find("did not come to rest"), std::string::npos) << run.stderr_text;
  const Json report = ReadJson(dir + "/out/report.json");
  EXPECT_EQ(report["cameras"]["cam-east"]["status"], "failed");
  EXPECT_FALSE(report["cameras"].contains("cam-west"));
  EXPECT_FALSE(fs::exists(dir + "/calibration.json"));
}

// Commissioning in autumn, the reservoir open: `--references` shoots each patrol station once after
// the calibration and leaves its reference keyframes in the daemon's database, no open-water
// reference (not declared); a rerun with `--open-water` (the calibration's shots replayed) adds
// each station's open-water reference per camera, with its patrol run, and no declaration stays
// open. Read back with the daemon's own store.
TEST_F(CommissionCamsimTest, ReferencesAndOpenWaterGoToTheDaemonsDatabase) {
  const std::string dir = TestDir("open-water");
  testing::CamsimProcess camsim({"--time", "2026-11-26T12:00:00Z", "--fps", "5"}, 60.0);
  const std::string config = WriteSiteConfig(dir, camsim);
  const std::string db = ReadJson(config)["storage"]["database"];
  const IcewatchRun first =
      RunIcewatch(dir, {"commission", "--config", config, "--out", dir + "/out", "--references"});
  ASSERT_EQ(first.exit_code, 0) << first.stderr_text;
  ExpectCalibrated(dir, ReservoirA());
  Json refs = ReadJson(dir + "/out/report.json")["references"];
  std::printf("--references: %.0f s, %s\n", first.seconds, refs.dump().c_str());
  const int stations = refs["stations"];
  ASSERT_GT(stations, 0);
  EXPECT_EQ(refs["stations_ok"], stations);
  EXPECT_GT(refs["keyframes_stored"].get<int>(), 0);
  EXPECT_EQ(refs["open_water_references_stored"], 0) << "open water not declared";
  int keyframes = 0;
  {
    daemon::Store store(db);
    keyframes = static_cast<int>(store.ReferenceList().size());
    EXPECT_EQ(keyframes, refs["keyframes_stored"].get<int>());
    EXPECT_TRUE(store.AppearanceList().empty());
    EXPECT_FALSE(store.ActiveOpenWater(daemon::Clock::now()).has_value());
    auto run = store.LastRun(refs["patrol"]);
    ASSERT_TRUE(run.has_value());
    EXPECT_EQ(run->trigger, "commission");
    EXPECT_EQ(run->status, "ok");
  }

  const IcewatchRun second =
      RunIcewatch(dir, {"commission", "--config", config, "--out", dir + "/out", "--open-water"});
  ASSERT_EQ(second.exit_code, 0) << second.stderr_text;
  refs = ReadJson(dir + "/out/report.json")["references"];
  std::printf("--open-water: %.0f s, %s\n", second.seconds, refs.dump().c_str());
  const int views = static_cast<int>(refs["views"].size());
  EXPECT_GE(views, stations);
  EXPECT_EQ(refs["open_water_references_stored"], views);
  daemon::Store store(db);
  const auto open_water = store.AppearanceList();
  ASSERT_EQ(static_cast<int>(open_water.size()), views);
  for (const auto& a : open_water) {
    SCOPED_TRACE(a.station + " " + a.camera_id);
    EXPECT_EQ(a.frames, 1);
    EXPECT_EQ(a.patrol_run_id, refs["patrol_run_id"].get<std::int64_t>());
    EXPECT_EQ(a.patrol, refs["patrol"]);
    EXPECT_TRUE(a.declaration_id.has_value());
    EXPECT_GT(daemon::AppearanceStatsFromJson(a).pixels, 1000);
  }
  EXPECT_FALSE(store.ActiveOpenWater(daemon::Clock::now()).has_value()) << "declaration consumed";
  EXPECT_GE(static_cast<int>(store.ReferenceList().size()), keyframes) << "keyframes kept";
}

TEST_F(CommissionCamsimTest, BadInputsNameTheArgument) {
  const std::string dir = TestDir("bad");
  testing::CamsimProcess camsim({"--time", kSceneTime, "--fps", "1"}, 60.0);
  const std::string config = WriteSiteConfig(dir, camsim);
  IcewatchRun run = RunIcewatch(dir, {"commission", "--config", config, "--cameras", "cam-north"});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.stderr_text.find("--cameras: cam-north is not a camera"), std::string::npos)
      << run.stderr_text;
  const std::string two_gcps = WriteSiteConfig(dir, camsim, [](Json& cfg) {
    cfg["site"]["gcps"] = Json::array({cfg["site"]["gcps"][0], cfg["site"]["gcps"][1]});
  });
  run = RunIcewatch(dir, {"commission", "--config", two_gcps});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.stderr_text.find("at least 3"), std::string::npos) << run.stderr_text;
  run = RunIcewatch(dir, {"commission", "--config", config, "--tilt-range", "10"});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.stderr_text.find("--tilt-range"), std::string::npos) << run.stderr_text;
  run = RunIcewatch(dir, {"commission", "--config", config, "--patrol", "hourly"});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.stderr_text.find("--patrol: only with --references"), std::string::npos)
      << run.stderr_text;
}

}  // namespace
}  // namespace icewatch
