// icewatch-camsim: serves every camera of a scenario over ONVIF, ISAPI, HTTP snapshot and RTSP
// on loopback, with runtime fault injection. See tools/camsim/README.md for ports and spaces.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "sim/renderer.h"
#include "sim/scenario.h"
#include "tools/camsim/camera_backend.h"
#include "tools/camsim/camera_context.h"
#include "tools/camsim/camera_server.h"
#include "tools/camsim/onvif_services.h"
#include "tools/camsim/render_command.h"
#include "tools/camsim/rtsp_server.h"
#include "tools/camsim/scenario_command.h"
#include "tools/common/args.h"

namespace icewatch::camsim {
namespace {

constexpr const char* kUsage =
    "usage: icewatch-camsim --scenario FILE [--listen 127.0.0.1] [--port-base N]\n"
    "         [--time ISO] [--time-scale K] [--user U] [--password P | --password-file F]\n"
    "         [--faults FILE] [--fps N] [--log-level info|warn|debug]\n"
    "       icewatch-camsim render ...   (one frame; see icewatch-camsim render --help)\n"
    "       icewatch-camsim scenario --random --seed N --out FILE   (a generated site)\n"
    "Camera i: ONVIF/ISAPI/snapshot HTTP on port-base+10i, RTSP on +10i+1, control on +10i+2;\n"
    "--port-base 0 (the default) picks free ports. Prints one JSON ready line on stdout.\n";

std::string ReadFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw tools::UsageError(what + ": cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int Serve(const std::vector<std::string>& argv) {
  const tools::Args args(argv, {"help"});
  if (args.HelpRequested()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  args.RejectUnknown({"scenario", "listen", "port-base", "time", "time-scale", "user", "password",
                      "password-file", "faults", "fps", "log-level", "help"});
  const std::string scenario_path = args.Str("scenario");
  const std::string host = args.Str("listen", "127.0.0.1");
  const long port_base = args.Int("port-base", 0);
  if (port_base < 0 || port_base > 65000) {
    throw tools::UsageError("--port-base " + std::to_string(port_base) + " is outside 0..65000");
  }
  const double scale = args.Num("time-scale", 1.0);
  if (scale <= 0 || scale > 1000) {
    throw tools::UsageError("--time-scale " + std::to_string(scale) + " is outside (0, 1000]");
  }
  Clock::time_point start = Clock::now();
  if (auto iso = args.OptStr("time")) {
    try {
      start = sim::ParseIsoTime(*iso);
    } catch (const std::exception& e) {
      throw tools::UsageError("--time '" + *iso + "': " + e.what());
    }
  }
  const std::string user = args.Str("user", "admin");
  std::string password = args.Str("password", "camsim");
  if (auto file = args.OptStr("password-file")) {
    if (args.Has("password"))
      throw tools::UsageError("give --password or --password-file, not both");
    password = ReadFile(*file, "--password-file");
    while (!password.empty() && (password.back() == '\n' || password.back() == '\r')) {
      password.pop_back();
    }
  }
  RtspService::Options rtsp_options;
  rtsp_options.frame_rate = static_cast<int>(args.Int("fps", 5));
  try {
    rtsp_options.Check();
  } catch (const std::exception& e) {
    throw tools::UsageError(std::string("--fps: ") + e.what());
  }
  spdlog::set_default_logger(spdlog::stderr_color_mt("camsim"));
  spdlog::set_level(spdlog::level::from_str(args.Str("log-level", "info")));

  const sim::Scenario scenario = sim::LoadScenario(scenario_path);
  if (scenario.cameras.empty()) {
    throw tools::UsageError("--scenario " + scenario_path + ": $.cameras is empty");
  }
  nlohmann::json initial_faults = nlohmann::json::object();
  if (auto file = args.OptStr("faults")) {
    try {
      initial_faults = nlohmann::json::parse(ReadFile(*file, "--faults"));
    } catch (const nlohmann::json::exception& e) {
      throw tools::UsageError("--faults " + *file + ": " + e.what());
    }
    if (!initial_faults.is_object()) {
      throw tools::UsageError("--faults " + *file + ": expected {camera id: faults}");
    }
    for (const auto& [id, value] : initial_faults.items()) {
      if (!scenario.FindCamera(id)) {
        throw tools::UsageError("--faults " + *file + ": $." + id + ": no such camera");
      }
    }
  }

  // Block the stop signals before any thread starts, then wait for them in main.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  const SceneClock clock(start, scale);
  auto renderer = std::make_shared<const sim::Renderer>(scenario);
  const size_t n = scenario.cameras.size();
  std::vector<std::unique_ptr<CameraBackend>> backends;
  std::vector<std::unique_ptr<FaultState>> faults(n);
  std::vector<std::unique_ptr<PresetStore>> presets(n);
  std::vector<std::unique_ptr<CameraContext>> contexts;
  RtspService rtsp(rtsp_options);
  for (size_t i = 0; i < n; ++i) {
    const sim::ScenarioCamera& cam = scenario.cameras[i];
    backends.push_back(MakeScenarioBackend(cam, renderer, clock.Now()));
    faults[i] = std::make_unique<FaultState>();
    presets[i] = std::make_unique<PresetStore>();
    auto ctx = std::make_unique<CameraContext>();
    ctx->id = cam.id;
    ctx->backend = backends.back().get();
    ctx->clock = &clock;
    ctx->faults = faults[i].get();
    ctx->presets = presets[i].get();
    ctx->host = host;
    ctx->user = user;
    ctx->password = password;
    ctx->zoom_curve_mm = cam.lens.zoom_curve_mm;
    ctx->jpeg_quality = scenario.appearance.jpeg_quality;
    rtsp.AddCamera(ctx.get(), port_base ? static_cast<int>(port_base + 10 * i + 1) : 0);
    contexts.push_back(std::move(ctx));
  }
  rtsp.Start();
  std::vector<std::unique_ptr<CameraServer>> servers;
  nlohmann::json ready = {{"ready", true},
                          {"scenario", scenario.name},
                          {"user", user},
                          {"cameras", nlohmann::json::array()}};
  for (size_t i = 0; i < n; ++i) {
    CameraContext* ctx = contexts[i].get();
    const std::string id = ctx->id;
    RtspHooks hooks{[&rtsp, id] { rtsp.DropSessions(id); },
                    [&rtsp, id](bool on) { rtsp.SetUnavailable(id, on); }};
    auto server = std::make_unique<CameraServer>(ctx, hooks);
    const int base = port_base ? static_cast<int>(port_base + 10 * i) : 0;
    server->Start(base, base ? base + 2 : 0);
    if (initial_faults.contains(id)) {
      try {
        server->ApplyFaults(initial_faults[id], "--faults: $." + id);
      } catch (const std::invalid_argument& e) {
        throw tools::UsageError(e.what());
      }
    }
    const std::string control =
        "http://" + host + ":" + std::to_string(server->control_port()) + "/control";
    ready["cameras"].push_back({{"id", id},
                                {"onvif", ctx->HttpBase() + kDevicePath},
                                {"isapi", ctx->HttpBase() + "/ISAPI"},
                                {"snapshot", ctx->HttpBase() + kSnapshotPath},
                                {"rtsp", ctx->RtspUri()},
                                {"control", control}});
    spdlog::info("{}: ONVIF {}{}  RTSP {}  control {}", id, ctx->HttpBase(), kDevicePath,
                 ctx->RtspUri(), control);
    servers.push_back(std::move(server));
  }
  std::cout << ready.dump() << std::endl;

  int sig = 0;
  sigwait(&stop_signals, &sig);
  spdlog::info("signal {}: stopping", sig);
  for (auto& s : servers) s->Stop();
  rtsp.Stop();
  return 0;
}

}  // namespace
}  // namespace icewatch::camsim

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (!args.empty() && args[0] == "--version") {
      std::printf("icewatch-camsim %s\n", ICEWATCH_VERSION);
      return 0;
    }
    if (!args.empty() && args[0] == "render") {
      return icewatch::tools::RunRenderCommand({args.begin() + 1, args.end()});
    }
    if (!args.empty() && args[0] == "scenario") {
      return icewatch::tools::RunScenarioCommand({args.begin() + 1, args.end()});
    }
    return icewatch::camsim::Serve(args);
  } catch (const icewatch::tools::UsageError& e) {
    std::fprintf(stderr, "icewatch-camsim: %s\n%s", e.what(), icewatch::camsim::kUsage);
    return 2;
  } catch (const icewatch::sim::ScenarioError& e) {
    std::fprintf(stderr, "icewatch-camsim: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "icewatch-camsim: %s\n", e.what());
    return 1;
  }
}
