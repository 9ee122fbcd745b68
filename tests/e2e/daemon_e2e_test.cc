// End-to-end: the real icewatchd binary with in-process fake cameras, over loopback HTTP.
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <httplib.h>

#include "daemon/store.h"
#include "tests/e2e/daemon_process.h"

namespace icewatch::e2e {
namespace {

using Json = nlohmann::json;
using namespace std::chrono_literals;
const char* kAuth = "Bearer e2e-token-0123456789abcdef";

// Polls until the latest measurement exists (or the timeout passes).
std::optional<Json> WaitForLatest(int port, std::chrono::milliseconds timeout, int min_id = 1) {
  httplib::Client c("127.0.0.1", port);
  auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto r = c.Get("/api/v1/ice/latest");
    if (r && r->status == 200) {
      Json j = Json::parse(r->body);
      if (j["id"].get<int>() >= min_id) return j;
    }
    std::this_thread::sleep_for(50ms);
  }
  return std::nullopt;
}

// Polls until no patrol is running (the run is recorded after its measurement).
bool WaitForIdle(int port, std::chrono::milliseconds timeout) {
  httplib::Client c("127.0.0.1", port);
  auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto r = c.Get("/api/v1/patrols");
    if (r && r->status == 200) {
      bool busy = false;
      const Json body = Json::parse(r->body);
      for (const auto& p : body["patrols"]) busy = busy || p["running"].get<bool>();
      if (!busy) return true;
    }
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

TEST(DaemonE2eTest, CheckConfigExitsZeroOrTwoNamingEveryPath) {
  std::string dir = MakeTempDir("check");
  DaemonProcess d(dir);
  Json cfg = FakeSiteConfig(dir, "fake://", "fake://", 3600);
  std::string out;
  EXPECT_EQ(RunIcewatchd({"--check-config", d.WriteConfig(cfg)}, &out), 0) << out;
  cfg["cameras"][1]["lens"]["pixel_um"] = -1;
  cfg["patrols"][0]["schedule"]["interval_s"] = "hourly";
  cfg["api"]["port"] = 99999;
  std::string bad = d.WriteConfig(cfg, "bad.json");
  out.clear();
  EXPECT_EQ(RunIcewatchd({"--check-config", bad}, &out), 2);
  for (const char* path : {"$.cameras[1].lens.pixel_um: got -1", "$.patrols[0].schedule.interval_s: got \"hourly\"",
                           "$.api.port: got 99999"}) {
    EXPECT_NE(out.find(path), std::string::npos) << path << " not in:\n" << out;
  }
  // An invalid config never starts the daemon (and touches no database).
  out.clear();
  EXPECT_EQ(RunIcewatchd({"--config", bad}, &out), 2);
  EXPECT_FALSE(std::filesystem::exists(dir + "/state/icewatch.db"));
}

TEST(DaemonE2eTest, PatrolLandsMeasurementAndApiAnswersTable) {
  std::string dir = MakeTempDir("api");
  DaemonProcess d(dir);
  // A long interval: the first run happens at startup, the next only when asked.
  ASSERT_TRUE(d.Start(d.WriteConfig(FakeSiteConfig(dir, "fake://?move_ms=50", "fake://?move_ms=50", 86400)))) << d.Log();
  auto latest = WaitForLatest(d.port(), 20s);
  ASSERT_TRUE(latest.has_value()) << d.Log();
  EXPECT_NEAR((*latest)["area_m2"].get<double>(), 21000, 1e-6);
  EXPECT_NEAR((*latest)["reservoir_area_m2"].get<double>(), 60000, 1e-6);
  EXPECT_EQ((*latest)["quality"], "ok");
  EXPECT_DOUBLE_EQ((*latest)["coverage"].get<double>(), 1.0);
  ASSERT_TRUE(WaitForIdle(d.port(), 10s));

  struct Case {
    const char* method;
    std::string path;
    const char* auth;
    int status;
    const char* slug;
  };
  const std::vector<Case> cases = {
      {"GET", "/api/v1/ice/latest", nullptr, 200, nullptr},
      {"GET", "/api/v1/ice?limit=5", nullptr, 200, nullptr},
      {"GET", "/api/v1/ice?limit=-5", nullptr, 400, "bad_parameter"},
      {"GET", "/api/v1/ice?to=2026-13-01T00:00:00Z", nullptr, 400, "bad_parameter"},
      {"GET", (*latest)["boundary_url"].get<std::string>(), nullptr, 200, nullptr},
      {"GET", "/api/v1/ice/424242/boundary.geojson", nullptr, 404, "measurement_not_found"},
      {"GET", "/api/v1/cameras", nullptr, 200, nullptr},
      {"GET", "/api/v1/patrols", nullptr, 200, nullptr},
      {"POST", "/api/v1/patrols/sweep/run", nullptr, 401, "unauthorized"},
      {"POST", "/api/v1/patrols/sweep/run", "Bearer nope", 403, "forbidden"},
      {"POST", "/api/v1/patrols/nosuch/run", kAuth, 404, "unknown_patrol"},
      {"POST", "/api/v1/patrols/sweep/run", kAuth, 202, nullptr},
      {"GET", "/api/v1/observations/1/overlay.jpg", nullptr, 200, nullptr},
      {"GET", "/api/v1/observations/0/overlay.jpg", nullptr, 400, "bad_parameter"},
      {"GET", "/api/v1/openapi.json", nullptr, 200, nullptr},
      {"GET", "/healthz", nullptr, 200, nullptr},
      {"GET", "/readyz", nullptr, 200, nullptr},
      {"GET", "/metrics", nullptr, 200, nullptr},
      {"GET", "/nothing/here", nullptr, 404, "not_found"},
  };
  httplib::Client c("127.0.0.1", d.port());
  for (const auto& k : cases) {
    httplib::Headers h;
    if (k.auth) h.emplace("Authorization", k.auth);
    auto r = std::string(k.method) == "GET" ? c.Get(k.path.c_str(), h) : c.Post(k.path.c_str(), h, "", "application/json");
    ASSERT_TRUE(r) << k.path;
    EXPECT_EQ(r->status, k.status) << k.method << " " << k.path << " -> " << r->body;
    if (k.slug) {
      EXPECT_EQ(Json::parse(r->body)["error"]["slug"], k.slug) << k.path;
    }
  }
  // The API-triggered run lands a second measurement.
  ASSERT_TRUE(WaitForLatest(d.port(), 20s, (*latest)["id"].get<int>() + 1).has_value()) << d.Log();
  auto geo = Json::parse(c.Get((*latest)["boundary_url"].get<std::string>().c_str())->body);
  EXPECT_EQ(geo["type"], "FeatureCollection");
  EXPECT_NEAR(geo["features"][0]["geometry"]["coordinates"][0][0][1].get<double>(), 41.2, 0.01);
  auto metrics = c.Get("/metrics")->body;
  EXPECT_NE(metrics.find("icewatch_measurements_total 2"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("icewatch_camera_up{camera=\"cam-west\"} 1"), std::string::npos);
  // SIGTERM: clean exit 0 within a few seconds.
  EXPECT_EQ(d.StopAndWait(SIGTERM, 5s), 0) << d.Log();
  EXPECT_NE(d.Log().find("stopped cleanly"), std::string::npos);
}

TEST(DaemonE2eTest, CameraFaultMidPatrolIsSurvivedAndReported) {
  std::string dir = MakeTempDir("fault");
  DaemonProcess d(dir);
  ASSERT_TRUE(d.Start(d.WriteConfig(FakeSiteConfig(dir, "fake://?move_ms=50", "fake://?move_ms=50&fail_after_moves=1", 86400))));
  auto latest = WaitForLatest(d.port(), 20s);
  ASSERT_TRUE(latest.has_value()) << d.Log();
  EXPECT_EQ((*latest)["quality"], "partial");
  EXPECT_EQ((*latest)["stations_ok"], 1);
  EXPECT_EQ((*latest)["stations_total"], 3);
  EXPECT_NEAR((*latest)["coverage"].get<double>(), 1.0 / 3.0, 1e-9);
  httplib::Client c("127.0.0.1", d.port());
  auto cams = Json::parse(c.Get("/api/v1/cameras")->body)["cameras"];
  ASSERT_EQ(cams.size(), 2u);
  for (const auto& cam : cams) {
    if (cam["id"] == "cam-east") {
      EXPECT_FALSE(cam["online"].get<bool>());
      EXPECT_GT(cam["errors"].get<int>(), 0);
      EXPECT_NE(cam["last_error"].get<std::string>().find("unreachable"), std::string::npos);
    } else {
      EXPECT_TRUE(cam["online"].get<bool>());
    }
  }
  EXPECT_EQ(c.Get("/readyz")->status, 200);  // one camera still measures
  auto patrols = Json::parse(c.Get("/api/v1/patrols")->body)["patrols"];
  EXPECT_EQ(patrols[0]["last_run"]["status"], "partial");
  EXPECT_NE(d.Log().find("[cam-east]"), std::string::npos);  // camera id in its log lines
  EXPECT_EQ(d.StopAndWait(SIGTERM, 5s), 0);
}

TEST(DaemonE2eTest, SighupWithBrokenConfigKeepsTheOldOne) {
  std::string dir = MakeTempDir("hup");
  DaemonProcess d(dir);
  Json cfg = FakeSiteConfig(dir, "fake://?move_ms=50", "fake://?move_ms=50", 86400);
  std::string path = d.WriteConfig(cfg);
  ASSERT_TRUE(d.Start(path));
  httplib::Client c("127.0.0.1", d.port());
  { std::ofstream(path) << "{\"site\": [1, 2"; }  // truncated JSON
  d.Signal(SIGHUP);
  ASSERT_TRUE(d.WaitForLog("rejected, keeping the running config", 5s)) << d.Log();
  auto p = c.Get("/api/v1/patrols");
  ASSERT_TRUE(p);
  EXPECT_EQ(Json::parse(p->body)["patrols"][0]["name"], "sweep");
  // A valid new config is applied; a changed port is kept and logged.
  cfg["patrols"][0]["name"] = "sweep2";
  cfg["api"]["port"] = 1;
  d.WriteConfig(cfg);
  d.Signal(SIGHUP);
  ASSERT_TRUE(d.WaitForLog("applied", 5s)) << d.Log();
  EXPECT_NE(d.Log().find("api.bind/api.port changed: needs a restart"), std::string::npos);
  EXPECT_EQ(Json::parse(c.Get("/api/v1/patrols")->body)["patrols"][0]["name"], "sweep2");
  EXPECT_EQ(d.StopAndWait(SIGTERM, 5s), 0);
}

TEST(DaemonE2eTest, KillNineDuringWritesThenRestartKeepsEveryCommittedRow) {
  std::string dir = MakeTempDir("kill9");
  DaemonProcess d(dir);
  // Back-to-back patrols (interval 1 s, fast cameras): measurements keep landing.
  std::string path = d.WriteConfig(FakeSiteConfig(dir, "fake://?move_ms=10", "fake://?move_ms=10", 1));
  ASSERT_TRUE(d.Start(path));
  httplib::Client c("127.0.0.1", d.port());
  std::set<int> seen;
  auto deadline = std::chrono::steady_clock::now() + 30s;
  while (seen.size() < 4 && std::chrono::steady_clock::now() < deadline) {
    auto r = c.Get("/api/v1/ice?limit=10000");
    if (r && r->status == 200) {
      const Json body = Json::parse(r->body);  // named: a temporary would dangle in the loop
      for (const auto& m : body["items"]) seen.insert(m["id"].get<int>());
    }
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_GE(seen.size(), 4u) << d.Log();
  EXPECT_EQ(d.StopAndWait(SIGKILL, 5s), 128 + SIGKILL);
  {
    daemon::Store store(dir + "/state/icewatch.db");
    EXPECT_EQ(store.IntegrityCheck(), "ok");
    for (int id : seen) EXPECT_TRUE(store.Measurement(id).has_value()) << "lost row " << id;
  }
  DaemonProcess again(dir);
  ASSERT_TRUE(again.Start(path)) << again.Log();
  httplib::Client c2("127.0.0.1", again.port());
  auto hist = Json::parse(c2.Get("/api/v1/ice?limit=10000")->body)["items"];
  std::set<int> after;
  for (const auto& m : hist) after.insert(m["id"].get<int>());
  for (int id : seen) EXPECT_TRUE(after.count(id)) << "lost row " << id;
  EXPECT_EQ(again.StopAndWait(SIGTERM, 5s), 0);
}

TEST(DaemonE2eTest, NotifiesReadyOnlyOnceTheApiListens) {
  std::string dir = MakeTempDir("notify");
  std::string sock_path = dir + "/notify.sock";
  int sock = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(sock, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock_path.c_str());
  ASSERT_EQ(bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  timeval tv{10, 0};
  setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);

  DaemonProcess d(dir);
  std::string path = d.WriteConfig(FakeSiteConfig(dir, "fake://", "fake://", 86400));
  std::thread starter([&] { d.Start(path, {{"NOTIFY_SOCKET", sock_path}, {"WATCHDOG_USEC", "2000000"}}); });
  // The child must inherit WATCHDOG_PID-less WATCHDOG_USEC: sd_watchdog_enabled accepts it.
  std::string ready_msg;
  bool watchdog = false;
  for (int i = 0; i < 20 && (ready_msg.empty() || !watchdog); ++i) {
    char buf[1024];
    ssize_t n = recv(sock, buf, sizeof buf - 1, 0);
    if (n <= 0) break;
    std::string msg(buf, static_cast<size_t>(n));
    if (msg.find("READY=1") != std::string::npos && ready_msg.empty()) {
      ready_msg = msg;
      // At the moment READY=1 arrives the port must already accept connections.
      auto pos = msg.find("127.0.0.1:");
      ASSERT_NE(pos, std::string::npos) << msg;
      int port = std::stoi(msg.substr(pos + 10));
      httplib::Client c("127.0.0.1", port);
      auto r = c.Get("/healthz");
      ASSERT_TRUE(r) << "READY=1 sent before the API listened";
      EXPECT_EQ(r->status, 200);
    }
    if (msg.find("WATCHDOG=1") != std::string::npos) watchdog = true;
  }
  starter.join();
  EXPECT_FALSE(ready_msg.empty()) << d.Log();
  EXPECT_TRUE(watchdog) << "no WATCHDOG=1 within the test window";
  EXPECT_EQ(d.StopAndWait(SIGTERM, 5s), 0);
  close(sock);
}

}  // namespace
}  // namespace icewatch::e2e
