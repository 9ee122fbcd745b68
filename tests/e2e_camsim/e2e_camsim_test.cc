// The main job end to end: icewatch-camsim serves both reservoir-a cameras (ONVIF + RTSP on free
// loopback ports), icewatchd runs config/demo.json against it (ports, state dir and a small patrol
// substituted), and the measurement is read over REST. Scene time 2026-12-20T12:00Z: the "snow"
// epoch, truth 35,282 m2 of a 61,976 m2 reservoir. One camsim serves every test of the binary
// (camsim_site.h); the signal tests are in e2e_camsim_signals_test.cc.
#include <gtest/gtest.h>

#include <cstdio>
#include <httplib.h>
#include <signal.h>

#include <chrono>
#include <string>
#include <thread>

#include "daemon/store.h"
#include "tests/camsim_http.h"
#include "tests/e2e_camsim/camsim_site.h"

namespace icewatch::e2e_camsim {
namespace {

using std::chrono::seconds;
using SteadyClock = std::chrono::steady_clock;
using E2eCamsimTest = CamsimSiteTest;

// The scheduled first patrol (fresh database) lands a measurement over REST near the truth.
TEST_F(E2eCamsimTest, PatrolMeasuresAreaNearTheScenarioTruth) {
  dir_ = e2e::MakeTempDir("measure");
  ASSERT_NO_FATAL_FAILURE(StartDaemon("measure", DemoConfig(dir_, 4)));
  e2e::DaemonProcess& d = *daemon_;
  const double truth = TruthAreaAt(kSceneTime);
  ASSERT_NEAR(truth, 35281.8, 1.0);
  EXPECT_TRUE(d.WaitForLog("aiming with pan-zero azimuth 3.", std::chrono::milliseconds(100)))
      << "calibrated mount not applied to aiming:\n"
      << d.Log();

  Json m = WaitForMeasurement(d, 0, seconds(240));
  ASSERT_TRUE(m.is_object()) << d.Log() << "\ncamsim:\n" << camsim().Log().substr(0, 4000);
  std::cout << "measurement: " << m.dump() << "\n";
  EXPECT_EQ(m["method"], "stereo");
  EXPECT_EQ(m["quality"], "ok") << d.Log();
  EXPECT_EQ(m["stations_ok"], m["stations_total"]);
  ASSERT_TRUE(m["area_m2"].is_number()) << m.dump();
  const double area = m["area_m2"].get<double>();
  const double reservoir = m["reservoir_area_m2"].get<double>();
  // Tolerance: 5 % of the reservoir (3,100 m2). Measured over camsim (RTSP H.264 frames) with
  // this 4-station plan since the visit waits for the stream to show the new view (8b4a2a0):
  // daemon_bench --cameras camsim 34,272-34,806 m2 over 6 patrols, this test 34,296-34,576 m2 in 3
  // runs (about -1 to -1.6 % of the reservoir). Before that fix stale frames spread it over
  // -11..+3 %, which this bound now fails, as it fails a broken chain: open water as ice
  // ~62,000 m2 (+43 %), nothing found 0 (-57 %).
  std::printf("e2e_camsim: measured %.0f m2, truth %.0f m2, reservoir %.0f m2\n", area, truth,
              reservoir);
  EXPECT_NEAR(area, truth, 0.05 * reservoir) << m.dump();
  EXPECT_NEAR(m["ice_fraction"].get<double>(), truth / reservoir, 0.05) << m.dump();
  EXPECT_GT(area, 0.0);
  EXPECT_GT(m["coverage"].get<double>(), 0.2) << m.dump();

  // The boundary is a GeoJSON FeatureCollection.
  Json b = GetJson(d.port(), m["boundary_url"].get<std::string>());
  ASSERT_TRUE(b.is_object());
  EXPECT_EQ(b["type"], "FeatureCollection");
  // After the measurement the patrol's stereo anchors are fitted for each camera's roll, which
  // the next patrol applies (measure/roll_selfcal; the 4-station e2e patrol may be too short
  // for an accepted fit, but the fit runs and says so per camera).
  EXPECT_TRUE(d.WaitForLog("roll self-calibration: cam-east", seconds(30))) << d.Log();
  EXPECT_EQ(d.StopAndWait(SIGTERM, seconds(15)), 0) << d.Log();
  // Every measured frame's pose was fitted to the surveyed shoreline (measure/shoreline_fit),
  // and the fit is in its observation's stats.
  daemon::Store store(dir_ + "/state/icewatch.db");
  const auto observations = store.Observations(m["id"].get<std::int64_t>());
  ASSERT_FALSE(observations.empty());
  for (const auto& o : observations) {
    if (o.status != "ok") continue;
    const Json seg = Json::parse(o.segmentation_json);
    ASSERT_TRUE(seg.contains("shoreline_fit")) << o.station << " " << o.camera_id << ": " << seg;
    EXPECT_TRUE(seg["shoreline_fit"]["accepted"].get<bool>())
        << o.station << " " << o.camera_id << ": " << seg["shoreline_fit"];
    EXPECT_GT(seg["shoreline_fit"]["samples"].get<int>(), 30);
  }
}

// A camera that answers HTTP 500 in the middle of a patrol: the station fails and is recorded,
// the patrol goes on and stores a partial measurement, the daemon keeps serving; once the fault
// is cleared the next patrol is complete again.
TEST_F(E2eCamsimTest, CameraFaultMidPatrolIsSurvivedAndReported) {
  dir_ = e2e::MakeTempDir("fault");
  ASSERT_NO_FATAL_FAILURE(StartDaemon("fault", DemoConfig(dir_, 3)));
  e2e::DaemonProcess& d = *daemon_;
  const std::string control = CameraControl("cam-east");
  ASSERT_FALSE(control.empty());
  const std::string faults_url = control + "/faults";  // control = http://host:port/control

  // The scheduled first patrol: switch the fault on once its first station has its frames.
  ASSERT_TRUE(d.WaitForLog("patrol demo (run 1", std::chrono::seconds(60))) << d.Log();
  // The first station completes when both cameras have a frame; then fault cam-east.
  const auto deadline = SteadyClock::now() + seconds(120);
  while (SteadyClock::now() < deadline) {
    httplib::Client c("127.0.0.1", d.port());
    auto r = c.Get("/metrics");
    if (r && r->body.find("icewatch_stations_total{") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  auto on = testing::HttpRequest("POST", faults_url, R"({"http_500": true})");
  ASSERT_EQ(on.status, 200) << on.body;

  Json m = WaitForMeasurement(d, 0, seconds(240));
  ASSERT_TRUE(m.is_object()) << d.Log();
  std::cout << "faulted patrol: " << m.dump() << "\n";
  EXPECT_EQ(m["quality"], "partial") << m.dump();
  EXPECT_LT(m["stations_ok"].get<int>(), m["stations_total"].get<int>());
  EXPECT_GE(m["stations_ok"].get<int>(), 1);
  Json run = LastRun(d.port());
  ASSERT_TRUE(run.is_object());
  EXPECT_EQ(run["status"], "partial") << run.dump();
  EXPECT_GE(run["stations_failed"].get<int>(), 1) << run.dump();
  // Alive, and the camera's health says what happened.
  {
    httplib::Client c("127.0.0.1", d.port());
    auto r = c.Get("/healthz");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
  }
  Json cams = GetJson(d.port(), "/api/v1/cameras");
  ASSERT_TRUE(cams.is_object());
  for (const auto& c : cams["cameras"]) {
    if (c["id"] == "cam-east") {
      EXPECT_GE(c["errors"].get<int>(), 1) << c.dump();
    }
  }

  // Clear the fault; the next patrol (by POST) is complete and measures again.
  auto off = testing::HttpRequest("POST", faults_url, R"({"http_500": false})");
  ASSERT_EQ(off.status, 200) << off.body;
  const std::int64_t first_id = m["id"].get<std::int64_t>();
  int code = -1;
  for (int i = 0; i < 50 && code != 202; ++i) {  // 409 while the first run finishes
    code = PostRun(d.port(), "demo");
    if (code != 202) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_EQ(code, 202);
  Json again = WaitForMeasurement(d, first_id, seconds(240));
  ASSERT_TRUE(again.is_object()) << d.Log();
  std::cout << "after the fault: " << again.dump() << "\n";
  EXPECT_EQ(again["quality"], "ok") << again.dump() << "\n" << d.Log();
  EXPECT_EQ(again["stations_ok"], again["stations_total"]);
  EXPECT_TRUE(again["area_m2"].is_number());
  EXPECT_EQ(d.StopAndWait(SIGTERM, seconds(15)), 0) << d.Log();
}

}  // namespace
}  // namespace icewatch::e2e_camsim
