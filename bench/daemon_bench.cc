// icewatchd benchmark (prints figures; not a test). Starts the real daemon with two cameras and
// reports:
//   - patrol duration vs the mechanical lower bound (sum of move + settle times the route needs),
//   - RSS after patrols, CPU share between patrols (10 s idle window from 12 s after the last
//     patrol, once the streams are paused),
//   - REST latency of GET /api/v1/ice/latest at a fixed request rate (p50/p99/max).
// Cameras: "fake" (in-process, 1920x1080 frames, every move move_ms, "fixed" measurement) or
// "camsim" (icewatch-camsim on the shared reservoir-a scenario: ONVIF moves, two 1080p RTSP
// streams at --fps, config/demo.json with its stereo measurement and PlanPatrol stations).
// Usage: daemon_bench [--cameras fake|camsim] [--rate 1000] [--seconds 5] [--move-ms 400]
//                     [--fps 10] [--stations 8] [--timeline] [--no-shore-pass]
//   --timeline: the daemon logs at debug level; prints each station's and patrol's timeline.
//   --no-shore-pass: camsim with config/demo.json's patrol without its shore pass.
// Season (issue 20): daemon_bench --epochs all|N|I-J [--scenario F] [--seeds N,M] [--fps 2]
//                     [--json OUT] [--no-shore-pass]
//   the same code as `icewatch bench daemon` (bench/daemon_season.h): icewatchd against
//   icewatch-camsim over ONVIF + RTSP, one patrol per ice epoch of the scenario.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

// Eigen before httplib: <resolv.h> (via httplib) defines _res, an Eigen parameter name.
// clang-format off
#include <Eigen/Core>
#include <httplib.h>
// clang-format on

#include "bench/daemon_season.h"
#include "daemon/store.h"
#include "daemon/time_util.h"
#include "tests/camsim_process.h"
#include "tests/e2e/daemon_process.h"

namespace {

using namespace std::chrono_literals;
using Json = nlohmann::json;
using icewatch::e2e::DaemonProcess;
using icewatch::bench::RssKb;

double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream rest(s.substr(s.rfind(')') + 2));
  std::string field;
  long utime = 0, stime = 0;
  for (int i = 3; i <= 15; ++i) {
    rest >> field;
    if (i == 14) utime = std::stol(field);
    if (i == 15) stime = std::stol(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// CPU seconds per thread ("name/tid"), from /proc/<pid>/task.
std::map<std::string, double> ThreadCpuSeconds(pid_t pid) {
  std::map<std::string, double> out;
  const std::string task = "/proc/" + std::to_string(pid) + "/task";
  for (const auto& e : std::filesystem::directory_iterator(task)) {
    std::ifstream in(e.path() / "stat");
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t open = s.find('('), close = s.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    std::istringstream rest(s.substr(close + 2));
    std::string field;
    long ticks = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i >= 14) ticks += std::stol(field);
    }
    out[s.substr(open + 1, close - open - 1) + "/" + e.path().filename().string()] +=
        static_cast<double>(ticks) / static_cast<double>(sysconf(_SC_CLK_TCK));
  }
  return out;
}

Json Get(int port, const char* path) {
  httplib::Client c("127.0.0.1", port);
  auto r = c.Get(path);
  return r && r->status == 200 ? Json::parse(r->body) : Json();
}

std::string g_scenario_path;  // --scenario (default reservoir-a)

std::string ScenarioPath() {
  if (!g_scenario_path.empty()) return g_scenario_path;
  return std::string(ICEWATCH_SOURCE_DIR) + "/../shared/scenarios/reservoir-a.json";
}

int Bench(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--epochs") != 0) continue;
    std::vector<std::string> args(argv + 1, argv + argc);
    try {
      const icewatch::bench::DaemonSeasonOptions options =
          icewatch::bench::ParseDaemonSeasonArgs(args, ScenarioPath());
      icewatch::bench::RunDaemonSeason(options, stdout);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "daemon_bench: %s\n", e.what());
      return 2;
    }
    return 0;
  }
  // fps and max_stations as the demo runs them (scripts/demo, config/demo.json).
  int rate = 1000, seconds = 5, move_ms = 400, fps = 10, max_stations = 8;
  std::string cameras = "fake";
  bool timeline = false, shore_pass = true;
  for (int i = 1; i < argc; i += 2) {
    if (!std::strcmp(argv[i], "--timeline")) {
      timeline = true;
      --i;
      continue;
    }
    if (!std::strcmp(argv[i], "--no-shore-pass")) {
      shore_pass = false;
      --i;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "daemon_bench: %s needs a value\n", argv[i]);
      return 2;
    }
    if (!std::strcmp(argv[i], "--rate"))
      rate = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seconds"))
      seconds = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--move-ms"))
      move_ms = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--fps"))
      fps = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--stations"))
      max_stations = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--cameras"))
      cameras = argv[i + 1];
    else if (!std::strcmp(argv[i], "--scenario"))
      g_scenario_path = argv[i + 1];
    else {
      std::fprintf(stderr, "daemon_bench: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  if (cameras != "fake" && cameras != "camsim") {
    std::fprintf(stderr, "daemon_bench: --cameras %s: expected fake or camsim\n", cameras.c_str());
    return 2;
  }
  if (rate <= 0 || seconds <= 0 || move_ms < 0 || fps <= 0 || max_stations <= 0) {
    std::fprintf(stderr,
                 "daemon_bench: --rate, --seconds, --fps, --stations must be > 0, "
                 "--move-ms >= 0\n");
    return 2;
  }
  const std::string dir = icewatch::e2e::MakeTempDir("bench_" + cameras);
  DaemonProcess d(dir);
  Json cfg;
  std::string patrol = "sweep", token = "e2e-token-0123456789abcdef";
  std::unique_ptr<icewatch::testing::CamsimProcess> camsim;
  if (cameras == "fake") {
    const std::string url = "fake://?width=1920&height=1080&move_ms=" + std::to_string(move_ms);
    cfg = icewatch::e2e::FakeSiteConfig(dir, url, url, 86400);
  } else {
    const std::string calibration = dir + "/calibration.json";
    const std::string cmd = std::string(ICEWATCH_BIN_DIR) + "/icewatch calibrate --scenario '" +
                            ScenarioPath() + "' --out '" + calibration + "' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "daemon_bench: failed: %s\n", cmd.c_str());
      return 1;
    }
    try {
      camsim = std::make_unique<icewatch::testing::CamsimProcess>(
          std::vector<std::string>{"--time", "2026-12-20T12:00:00Z", "--fps", std::to_string(fps)},
          60.0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "daemon_bench: icewatch-camsim did not start: %s\n", e.what());
      return 1;
    }
    std::map<std::string, std::string> urls;
    for (const auto& c : camsim->cameras()) urls[c.id] = c.onvif;
    patrol = "demo";
    token = "bench-camsim-token-0123456789";
    cfg = icewatch::e2e::DemoSiteConfig(dir, urls, calibration, max_stations, token,
                                        icewatch::testing::kCamsimPassword, shore_pass);
    std::printf(
        "cameras: icewatch-camsim, 2 x 1920x1080 RTSP at %d fps, up to %d stations, "
        "stereo measurement\n",
        fps, max_stations);
  }
  cfg["logging"]["level"] = timeline ? "debug" : "info";  // the ready line is an info line
  const double steady_s = cfg["cameras"][0]["timeouts"]["steady_s"].get<double>();
  const double speed = cfg["patrols"][0].value("speed", 1.0);
  if (!d.Start(d.WriteConfig(cfg), {}, std::chrono::seconds(60))) {
    std::fprintf(stderr, "daemon did not start:\n%s", d.Log().c_str());
    return 1;
  }
  // Patrols: the startup run plus two on request.
  const std::string auth = "Bearer " + token;
  const std::string run_path = "/api/v1/patrols/" + patrol + "/run";
  std::vector<double> durations;
  std::vector<std::string> starts;  // ISO times the patrols started
  std::vector<std::int64_t> measurement_ids;
  std::vector<int> station_counts;
  for (int run = 0; run < 3; ++run) {
    if (run > 0) {
      httplib::Client c("127.0.0.1", d.port());
      c.Post(run_path.c_str(), {{"Authorization", auth}}, "", "application/json");
    }
    for (int i = 0; i < 6000; ++i) {  // 5 min
      Json p = Get(d.port(), "/api/v1/patrols");
      if (!p.is_null() && !p["patrols"][0]["running"].get<bool>() &&
          p["patrols"][0]["last_run"].is_object() &&
          p["patrols"][0]["last_run"]["id"].get<int>() == run + 1 &&
          !p["patrols"][0]["last_run"]["duration_s"].is_null()) {
        durations.push_back(p["patrols"][0]["last_run"]["duration_s"].get<double>());
        starts.push_back(p["patrols"][0]["last_run"]["started"].get<std::string>());
        Json m = Get(d.port(), "/api/v1/ice/latest");
        measurement_ids.push_back(m.is_null() ? 0 : m["id"].get<std::int64_t>());
        station_counts.push_back(m.is_null() ? 0 : m["stations_total"].get<int>());
        if (!m.is_null() && cameras == "camsim") {
          std::printf("patrol %d measured %.0f m2 (%s, %d/%d stations)\n", run + 1,
                      m["area_m2"].is_number() ? m["area_m2"].get<double>() : -1.0,
                      m["quality"].get<std::string>().c_str(), m["stations_ok"].get<int>(),
                      m["stations_total"].get<int>());
        }
        break;
      }
      std::this_thread::sleep_for(50ms);
    }
  }
  std::vector<double> bounds;
  if (cameras == "fake") {
    // The fake heads move every station in move_ms and settle in steady_s: that is the floor.
    for (int n : station_counts) bounds.push_back(n * (move_ms / 1000.0 + steady_s));
  } else {
    bounds = icewatch::bench::CamsimBounds(ScenarioPath(), dir + "/state/icewatch.db", measurement_ids, speed);
  }
  for (size_t i = 0; i < durations.size() && i < bounds.size(); ++i) {
    std::printf("patrol %zu: %.3f s, mechanical lower bound %.3f s, ratio %.2f (target <= 1.3)\n",
                i + 1, durations[i], bounds[i], durations[i] / bounds[i]);
  }
  // The cameras' share of a patrol: from its start to the last frame it captured (the duration
  // above also holds the last station's measurement and the merge, which no head waits for).
  {
    icewatch::daemon::Store store(dir + "/state/icewatch.db");
    for (size_t i = 0; i < measurement_ids.size() && i < bounds.size() && i < starts.size(); ++i) {
      const auto started = icewatch::daemon::ParseIso(starts[i]);
      std::optional<icewatch::daemon::Clock::time_point> last;
      for (const auto& o : store.Observations(measurement_ids[i])) {
        if (!last || o.time > *last) last = o.time;
      }
      if (!started || !last) continue;
      const double camera_s = std::chrono::duration<double>(*last - *started).count();
      std::printf("patrol %zu: cameras done after %.3f s (start to last frame), %.2fx the bound\n",
                  i + 1, camera_s, camera_s / bounds[i]);
    }
  }
  if (timeline) {
    std::istringstream log(d.Log());
    std::string line;
    while (std::getline(log, line)) {
      if (line.find("timeline") != std::string::npos) std::printf("  %s\n", line.c_str());
    }
  }
  std::printf("rss right after the last patrol: %.1f MB\n", RssKb(d.pid()) / 1024.0);
  // Streams still open (as between patrols a few seconds apart), the patrol's heap trimmed.
  std::this_thread::sleep_for(3s);
  std::printf("rss 3 s after the last patrol, streams open: %.1f MB\n", RssKb(d.pid()) / 1024.0);
  // Between patrols proper: the workers pause their streams 10 s after the last station.
  std::this_thread::sleep_for(9s);
  const double cpu0 = CpuSeconds(d.pid());
  const auto threads0 = ThreadCpuSeconds(d.pid());
  std::this_thread::sleep_for(10s);
  const double cpu1 = CpuSeconds(d.pid());
  const auto threads1 = ThreadCpuSeconds(d.pid());
  std::printf("cpu between patrols: %.2f %% of one core over 10 s (target <= 5 %%)\n",
              (cpu1 - cpu0) / 10.0 * 100.0);
  // Steady between patrols (the daemon trims its heap once a patrol's thread is done).
  std::printf("rss between patrols (after the idle window): %.1f MB (target <= 200 MB)\n",
              static_cast<double>(RssKb(d.pid())) / 1024.0);
  // Where it goes, by thread (a thread that ended in the window is missing).
  std::vector<std::pair<double, std::string>> busy;
  for (const auto& [name, s1] : threads1) {
    auto it = threads0.find(name);
    const double used = s1 - (it == threads0.end() ? 0.0 : it->second);
    if (used > 0) busy.emplace_back(used, name);
  }
  std::sort(busy.rbegin(), busy.rend());
  for (size_t i = 0; i < busy.size() && i < 6; ++i) {
    std::printf("  thread %-22s %.2f %% of one core\n", busy[i].second.c_str(),
                busy[i].first / 10.0 * 100.0);
  }

  // Open-loop load: `rate` requests/s spread over 8 keep-alive clients.
  const int clients = 8;
  std::vector<std::vector<double>> lat(clients);
  std::atomic<int> errors{0};
  std::vector<std::thread> threads;
  threads.reserve(clients);
  const auto start = std::chrono::steady_clock::now() + 100ms;
  for (int t = 0; t < clients; ++t) {
    threads.emplace_back([&, t] {
      httplib::Client c("127.0.0.1", d.port());
      c.set_keep_alive(true);
      const auto period = std::chrono::nanoseconds(1'000'000'000LL * clients / rate);
      auto next = start + period * t / clients;
      const auto end = start + std::chrono::seconds(seconds);
      while (next < end) {
        std::this_thread::sleep_until(next);
        auto t0 = std::chrono::steady_clock::now();
        auto r = c.Get("/api/v1/ice/latest");
        auto t1 = std::chrono::steady_clock::now();
        if (!r || r->status != 200) errors++;
        // Latency from the scheduled send time: includes any queueing (no coordinated omission).
        lat[t].push_back(
            std::chrono::duration<double, std::milli>(t1 - std::min(t0, next)).count());
        next += period;
      }
    });
  }
  for (auto& th : threads) th.join();
  std::vector<double> all;
  for (auto& v : lat) all.insert(all.end(), v.begin(), v.end());
  std::sort(all.begin(), all.end());
  auto q = [&](double p) {
    return all.empty() ? 0.0 : all[static_cast<size_t>(p * (all.size() - 1))];
  };
  std::printf(
      "GET /api/v1/ice/latest at %d req/s for %d s: %zu requests, %d errors, p50 %.3f ms, "
      "p99 %.3f ms, max %.3f ms (target p99 <= 10 ms)\n",
      rate, seconds, all.size(), errors.load(), q(0.5), q(0.99), all.empty() ? 0.0 : all.back());
  std::printf("rss after load: %.1f MB\n", RssKb(d.pid()) / 1024.0);
  d.StopAndWait(SIGTERM, 10s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Bench(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "daemon_bench: %s\n", e.what());
    return 1;
  }
}
