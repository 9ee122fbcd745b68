// icewatchd benchmark (prints figures; not a test). Starts the real daemon with two "fake"
// cameras (1920x1080 frames) and reports:
//   - patrol duration vs the mechanical lower bound (sum of move + settle times the route needs),
//   - RSS after patrols, CPU share between patrols (10 s idle window),
//   - REST latency of GET /api/v1/ice/latest at a fixed request rate (p50/p99/max).
// Usage: daemon_bench [--rate 1000] [--seconds 5] [--move-ms 400] [--timeline]
//   --timeline: the daemon logs at debug level; prints each station's and patrol's timeline.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>

#include "tests/e2e/daemon_process.h"

namespace {

using namespace std::chrono_literals;
using Json = nlohmann::json;
using icewatch::e2e::DaemonProcess;

long RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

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

Json Get(int port, const char* path) {
  httplib::Client c("127.0.0.1", port);
  auto r = c.Get(path);
  return r && r->status == 200 ? Json::parse(r->body) : Json();
}

}  // namespace

int main(int argc, char** argv) {
  int rate = 1000, seconds = 5, move_ms = 400;
  bool timeline = false;
  for (int i = 1; i < argc; i += 2) {
    if (!std::strcmp(argv[i], "--timeline")) {
      timeline = true;
      --i;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "daemon_bench: %s needs a value\n", argv[i]);
      return 2;
    }
    if (!std::strcmp(argv[i], "--rate")) rate = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seconds")) seconds = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--move-ms")) move_ms = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "daemon_bench: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  const std::string dir = icewatch::e2e::MakeTempDir("bench");
  DaemonProcess d(dir);
  const std::string url = "fake://?width=1920&height=1080&move_ms=" + std::to_string(move_ms);
  Json cfg = icewatch::e2e::FakeSiteConfig(dir, url, url, 86400);
  cfg["logging"]["level"] = timeline ? "debug" : "info";  // the ready line is an info line
  const double steady_s = cfg["cameras"][0]["timeouts"]["steady_s"].get<double>();
  const int stations = static_cast<int>(cfg["patrols"][0]["stations"].size());
  if (!d.Start(d.WriteConfig(cfg))) {
    std::fprintf(stderr, "daemon did not start:\n%s", d.Log().c_str());
    return 1;
  }
  // Patrols: the startup run plus two on request.
  const char* auth = "Bearer e2e-token-0123456789abcdef";
  std::vector<double> durations;
  for (int run = 0; run < 3; ++run) {
    if (run > 0) {
      httplib::Client c("127.0.0.1", d.port());
      c.Post("/api/v1/patrols/sweep/run", {{"Authorization", auth}}, "", "application/json");
    }
    for (int i = 0; i < 600; ++i) {
      Json p = Get(d.port(), "/api/v1/patrols");
      if (!p.is_null() && !p["patrols"][0]["running"].get<bool>() &&
          p["patrols"][0]["last_run"].is_object() &&
          p["patrols"][0]["last_run"]["id"].get<int>() == run + 1 &&
          !p["patrols"][0]["last_run"]["duration_s"].is_null()) {
        durations.push_back(p["patrols"][0]["last_run"]["duration_s"].get<double>());
        break;
      }
      std::this_thread::sleep_for(50ms);
    }
  }
  // The fake heads move every station in move_ms and settle in steady_s: that is the floor.
  const double bound_s = stations * (move_ms / 1000.0 + steady_s);
  for (size_t i = 0; i < durations.size(); ++i) {
    std::printf("patrol %zu: %.3f s, mechanical lower bound %.3f s, ratio %.2f (target <= 1.3)\n",
                i + 1, durations[i], bound_s, durations[i] / bound_s);
  }
  if (timeline) {
    std::istringstream log(d.Log());
    std::string line;
    while (std::getline(log, line)) {
      if (line.find("timeline") != std::string::npos) std::printf("  %s\n", line.c_str());
    }
  }
  std::printf("rss after patrols: %.1f MB (target <= 200 MB)\n", RssKb(d.pid()) / 1024.0);
  const double cpu0 = CpuSeconds(d.pid());
  std::this_thread::sleep_for(10s);
  const double cpu1 = CpuSeconds(d.pid());
  std::printf("cpu between patrols: %.2f %% of one core over 10 s (target <= 5 %%)\n",
              (cpu1 - cpu0) / 10.0 * 100.0);

  // Open-loop load: `rate` requests/s spread over 8 keep-alive clients.
  const int clients = 8;
  std::vector<std::vector<double>> lat(clients);
  std::atomic<int> errors{0};
  std::vector<std::thread> threads;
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
        lat[t].push_back(std::chrono::duration<double, std::milli>(t1 - std::min(t0, next)).count());
        next += period;
      }
    });
  }
  for (auto& th : threads) th.join();
  std::vector<double> all;
  for (auto& v : lat) all.insert(all.end(), v.begin(), v.end());
  std::sort(all.begin(), all.end());
  auto q = [&](double p) { return all.empty() ? 0.0 : all[static_cast<size_t>(p * (all.size() - 1))]; };
  std::printf("GET /api/v1/ice/latest at %d req/s for %d s: %zu requests, %d errors, p50 %.3f ms, "
              "p99 %.3f ms, max %.3f ms (target p99 <= 10 ms)\n",
              rate, seconds, all.size(), errors.load(), q(0.5), q(0.99), all.empty() ? 0.0 : all.back());
  std::printf("rss after load: %.1f MB\n", RssKb(d.pid()) / 1024.0);
  d.StopAndWait(SIGTERM, 10s);
  return 0;
}
