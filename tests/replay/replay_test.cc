// Replays every tests/replay/<vendor>/*.log through a loopback server, runs the steps the log
// names against the real driver, and compares the transcript with <name>.expected.
// ICEWATCH_REPLAY_UPDATE=1 rewrites the expected files (review the diff before committing).
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "drivers/describable.h"
#include "drivers/onvif/wsse.h"
#include "drivers/registry.h"
#include "drivers/wait_idle.h"
#include "tests/replay/replay_log.h"

namespace icewatch::replay {
namespace {

namespace fs = std::filesystem;
using drivers::DriverError;

std::vector<std::string> Logs() {
  std::vector<std::string> out;
  for (const auto& entry : fs::recursive_directory_iterator(ICEWATCH_SOURCE_DIR "/tests/replay")) {
    if (entry.path().extension() == ".log") out.push_back(entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f", v);
  return buf;
}

std::string Describe(const drivers::PtzStatus& s) {
  std::string out = "pan=" + Fmt(s.position.pan_deg) + " tilt=" + Fmt(s.position.tilt_deg) +
                    " zoom=" + Fmt(s.position.zoom) + " move=" + drivers::ToString(s.move_status);
  if (s.device_time) out += " device_time=" + drivers::onvif::FormatIsoUtc(*s.device_time);
  return out;
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, sep)) {
    const auto b = item.find_first_not_of(' ');
    if (b != std::string::npos) out.push_back(item.substr(b, item.find_last_not_of(' ') - b + 1));
  }
  return out;
}

std::string RunStep(drivers::PtzDriver& driver, const std::string& step) {
  const auto colon = step.find(':');
  const std::string name = step.substr(0, colon);
  const std::string arg = colon == std::string::npos ? "" : step.substr(colon + 1);
  if (name == "connect") {
    driver.Connect();
    return "ok";
  }
  if (name == "status") return Describe(driver.GetStatus());
  if (name == "presets") {
    std::string out;
    for (const auto& p : driver.GetPresets()) {
      out += (out.empty() ? "" : "; ") + p.token + "=" + p.name;
      if (p.position) out += " (pan " + Fmt(p.position->pan_deg) + ")";
    }
    return out.empty() ? "(none)" : out;
  }
  if (name == "move") {
    const auto v = Split(arg, ',');
    if (v.size() != 4) throw std::runtime_error("move needs pan,tilt,zoom,speed");
    driver.AbsoluteMove({std::stod(v[0]), std::stod(v[1]), std::stod(v[2])}, std::stod(v[3]));
    return "ok";
  }
  if (name == "goto") {
    driver.GotoPreset(arg, 1.0);
    return "ok";
  }
  if (name == "set_preset") return "token " + driver.SetPreset(arg);
  if (name == "stop") {
    driver.Stop();
    return "ok";
  }
  if (name == "stream_uri") return driver.StreamUri();
  if (name == "snapshot_uri") return driver.SnapshotUri();
  if (name == "wait_idle") {
    drivers::WaitIdleOptions o;
    o.stable_for = std::chrono::milliseconds(std::stoi(arg));
    o.poll_interval = std::chrono::milliseconds(5);
    o.timeout = std::chrono::milliseconds(5000);
    const auto r = drivers::WaitUntilIdle(driver, o);
    const char* outcome = r.outcome == drivers::WaitIdleOutcome::kIdle     ? "idle"
                          : r.outcome == drivers::WaitIdleOutcome::kStable ? "stable"
                                                                           : "timeout";
    return std::string(outcome) + " at " +
           (r.last_status ? Describe(*r.last_status) : std::string("(no status)"));
  }
  if (name == "describe") {
    auto* d = dynamic_cast<drivers::Describable*>(&driver);
    if (d == nullptr) return "(not describable)";
    nlohmann::json j = d->Describe();
    return arg.empty() ? j.dump() : j.at(arg).dump();
  }
  throw std::runtime_error("unknown step '" + step + "'");
}

class Replay : public ::testing::TestWithParam<std::string> {};

TEST_P(Replay, MatchesExpectedTranscript) {
  const std::string path = GetParam();
  const ReplayLog log = LoadReplayLog(path);
  for (const char* key : {"driver", "steps"}) {
    ASSERT_TRUE(log.header.count(key)) << path << ": header '# " << key << ":' missing";
  }
  ASSERT_TRUE(log.header.count("camera") || log.header.count("source"))
      << path << ": needs '# camera:' or '# source:'";
  ReplayServer server(log);
  const std::string port = std::to_string(server.port());

  drivers::CameraConnection c;
  c.camera_id = "replay";
  c.driver = log.header.at("driver");
  std::string url = log.header.count("url") ? log.header.at("url") : "http://{{HOST}}/";
  const auto pos = url.find("{{HOST}}");
  if (pos != std::string::npos) url.replace(pos, 8, "127.0.0.1:" + port);
  c.url = url;
  c.user = log.header.count("user") ? log.header.at("user") : "admin";
  c.password = log.header.count("password") ? log.header.at("password") : "password";
  c.options = log.header.count("options") ? nlohmann::json::parse(log.header.at("options"))
                                          : nlohmann::json::object();
  if (!c.options.contains("timeout_ms")) c.options["timeout_ms"] = 3000;
  if (!c.options.contains("connect_timeout_ms")) c.options["connect_timeout_ms"] = 1000;

  std::string transcript;
  auto driver = drivers::MakePtzDriver(c);
  for (const std::string& step : Split(log.header.at("steps"), ';')) {
    std::string result;
    try {
      result = RunStep(*driver, step);
    } catch (const DriverError& e) {
      result = std::string("error ") + drivers::ToString(e.kind()) + " op=" + e.operation() +
               (e.fault_code().empty() ? "" : " code=" + e.fault_code());
    }
    transcript += step + ": " + result + "\n";
  }
  for (const auto& u : server.Unmatched()) transcript += "unmatched request: " + u + "\n";
  for (int line : server.UnusedLines()) {
    transcript += "unused exchange at line " + std::to_string(line) + "\n";
  }
  for (auto p = transcript.find(port); p != std::string::npos; p = transcript.find(port, p)) {
    transcript.replace(p, port.size(), "{{PORT}}");
  }

  const std::string expected_path = fs::path(path).replace_extension(".expected").string();
  if (std::getenv("ICEWATCH_REPLAY_UPDATE") != nullptr) {
    std::ofstream(expected_path) << transcript;
  }
  std::ifstream in(expected_path);
  ASSERT_TRUE(in) << expected_path << " missing; transcript was:\n" << transcript;
  std::stringstream expected;
  expected << in.rdbuf();
  EXPECT_EQ(transcript, expected.str()) << "replay of " << path;
}

INSTANTIATE_TEST_SUITE_P(Logs, Replay, ::testing::ValuesIn(Logs()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name =
                               fs::path(info.param).parent_path().filename().string() + "_" +
                               fs::path(info.param).stem().string();
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace icewatch::replay
