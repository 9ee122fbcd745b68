// SIGHUP, SIGTERM and kill -9 against icewatchd on the shared icewatch-camsim (real ONVIF moves,
// RTSP frames, stereo measurement); the fake-camera versions are in tests/e2e/daemon_e2e_test.cc.
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>

#include <chrono>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include "daemon/store.h"
#include "tests/e2e_camsim/camsim_site.h"

namespace icewatch::e2e_camsim {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using SteadyClock = std::chrono::steady_clock;
using E2eCamsimSignalsTest = CamsimSiteTest;

// A truncated file on SIGHUP, while the startup patrol runs, is refused: the old config keeps
// running and its patrol still lands a stereo measurement. A valid file is then applied.
TEST_F(E2eCamsimSignalsTest, SighupWithBrokenConfigKeepsTheOldOne) {
  dir_ = e2e::MakeTempDir("camsim_hup");
  Json cfg = DemoConfig(dir_, 1);
  ASSERT_NO_FATAL_FAILURE(StartDaemon("hup", cfg));
  e2e::DaemonProcess& d = *daemon_;
  ASSERT_TRUE(d.WaitForLog("patrol demo (run 1", seconds(30))) << d.Log();
  { std::ofstream(config_path_) << "{\"site\": [1, 2"; }
  d.Signal(SIGHUP);
  ASSERT_TRUE(d.WaitForLog("rejected, keeping the running config", seconds(10))) << d.Log();
  Json p = GetJson(d.port(), "/api/v1/patrols");
  ASSERT_TRUE(p.is_object());
  EXPECT_EQ(p["patrols"][0]["name"], "demo");
  Json m = WaitForMeasurement(d, 0, seconds(120));
  ASSERT_TRUE(m.is_object()) << d.Log();
  EXPECT_EQ(m["method"], "stereo");
  EXPECT_EQ(m["quality"], "ok") << m.dump();
  EXPECT_TRUE(m["area_m2"].is_number()) << m.dump();
  Json cams = GetJson(d.port(), "/api/v1/cameras");
  ASSERT_TRUE(cams.is_object());
  for (const auto& c : cams["cameras"]) EXPECT_TRUE(c["online"].get<bool>()) << c.dump();

  // A valid file is applied; the changed port needs a restart and is kept (and logged).
  cfg["patrols"][0]["name"] = "demo2";
  cfg["api"]["port"] = 1;
  d.WriteConfig(cfg);
  d.Signal(SIGHUP);
  ASSERT_TRUE(d.WaitForLog("applied", seconds(10))) << d.Log();
  EXPECT_NE(d.Log().find("api.bind/api.port changed: needs a restart"), std::string::npos);
  p = GetJson(d.port(), "/api/v1/patrols");
  ASSERT_TRUE(p.is_object());
  EXPECT_EQ(p["patrols"][0]["name"], "demo2");
  EXPECT_EQ(d.StopAndWait(SIGTERM, seconds(15)), 0) << d.Log();
}

// SIGTERM in the middle of a patrol over camsim: exit 0 within a few seconds, the run recorded
// as aborted, the database intact.
TEST_F(E2eCamsimSignalsTest, SigtermMidPatrolIsClean) {
  dir_ = e2e::MakeTempDir("camsim_term");
  ASSERT_NO_FATAL_FAILURE(StartDaemon("term", DemoConfig(dir_, 3)));
  e2e::DaemonProcess& d = *daemon_;
  // Once the first station has its frames, the cameras are moving to the second one.
  const auto deadline = SteadyClock::now() + seconds(60);
  bool station_done = false;
  while (!station_done && SteadyClock::now() < deadline) {
    httplib::Client c("127.0.0.1", d.port());
    auto r = c.Get("/metrics");
    station_done = r && r->body.find("icewatch_stations_total{") != std::string::npos;
    if (!station_done) std::this_thread::sleep_for(milliseconds(100));
  }
  ASSERT_TRUE(station_done) << d.Log();
  const auto sent = SteadyClock::now();
  EXPECT_EQ(d.StopAndWait(SIGTERM, seconds(10)), 0) << d.Log();
  const double stop_s = std::chrono::duration<double>(SteadyClock::now() - sent).count();
  std::cout << "SIGTERM mid-patrol: exited in " << stop_s << " s\n";
  if (stop_s > 3) std::cout << d.Log();  // where the time went
  EXPECT_NE(d.Log().find("stopped cleanly"), std::string::npos) << d.Log();
  daemon::Store store(dir_ + "/state/icewatch.db");
  EXPECT_EQ(store.IntegrityCheck(), "ok");
  auto run = store.LastRun("demo");
  ASSERT_TRUE(run.has_value());
  EXPECT_EQ(run->status, "aborted") << run->detail;
  EXPECT_LT(run->stations_ok + run->stations_failed, 3);
}

// Back-to-back one-station patrols over camsim keep committing rows; kill -9, then the database
// passes integrity_check, and a restarted daemon serves every row seen before the kill.
TEST_F(E2eCamsimSignalsTest, KillNineDuringWritesThenRestartKeepsEveryCommittedRow) {
  dir_ = e2e::MakeTempDir("camsim_kill9");
  Json cfg = DemoConfig(dir_, 1);
  cfg["patrols"][0]["schedule"] = {{"interval_s", 1}};
  ASSERT_NO_FATAL_FAILURE(StartDaemon("kill9", cfg));
  e2e::DaemonProcess& d = *daemon_;
  std::set<int> seen;
  const auto deadline = SteadyClock::now() + seconds(120);
  while (seen.size() < 3 && SteadyClock::now() < deadline) {
    Json body = GetJson(d.port(), "/api/v1/ice?limit=10000");
    if (body.is_object()) {
      for (const auto& m : body["items"]) seen.insert(m["id"].get<int>());
    }
    std::this_thread::sleep_for(milliseconds(100));
  }
  ASSERT_GE(seen.size(), 3u) << d.Log();
  // The next patrol is already under way (interval 1 s): kill it mid-run.
  ASSERT_TRUE(d.WaitForLog("patrol demo (run " + std::to_string(seen.size() + 1), seconds(30)))
      << d.Log();
  EXPECT_EQ(d.StopAndWait(SIGKILL, seconds(5)), 128 + SIGKILL);
  {
    daemon::Store store(dir_ + "/state/icewatch.db");
    EXPECT_EQ(store.IntegrityCheck(), "ok");
    for (int id : seen) EXPECT_TRUE(store.Measurement(id).has_value()) << "lost row " << id;
  }
  e2e::DaemonProcess again(dir_);
  ASSERT_TRUE(again.Start(config_path_, {}, seconds(30))) << again.Log();
  Json hist = GetJson(again.port(), "/api/v1/ice?limit=10000");
  ASSERT_TRUE(hist.is_object());
  std::set<int> after;
  for (const auto& m : hist["items"]) after.insert(m["id"].get<int>());
  for (int id : seen) EXPECT_TRUE(after.count(id)) << "lost row " << id;
  EXPECT_EQ(again.StopAndWait(SIGTERM, seconds(15)), 0) << again.Log();
}

}  // namespace
}  // namespace icewatch::e2e_camsim
