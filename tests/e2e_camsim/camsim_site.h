// One icewatch-camsim process (both reservoir-a cameras over ONVIF + RTSP on free loopback
// ports, started by a gtest environment) serves every test the process runs; each test starts
// its own icewatchd with its own state dir. ctest runs each test in its own process, so the
// `icewatch calibrate` output is also cached in the build tree (redone when the scenario or the
// icewatch binary is newer).
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/camsim_process.h"
#include "tests/e2e/daemon_process.h"

namespace icewatch::e2e_camsim {

using Json = nlohmann::json;

inline constexpr const char* kSceneTime = "2026-12-20T12:00:00Z";
inline constexpr const char* kToken = "e2e-camsim-token-0123456789";

std::string ScenarioPath();
// The truth of the epoch in force at scene time t (the last one starting at or before it).
double TruthAreaAt(const std::string& t);

class CamsimSiteTest : public ::testing::Test {
 protected:
  void SetUp() override;

  // config/demo.json on the shared camsim with this test's state dir, token and a patrol of
  // max_stations (interval 1 day: the first run is due at once, then by POST).
  static Json DemoConfig(const std::string& dir, int max_stations);
  // A fresh dir, the config written there, icewatchd started on it (ASSERTs inside).
  void StartDaemon(const std::string& name, const Json& config);
  static testing::CamsimProcess& camsim();
  std::string CameraControl(const std::string& id) const;  // http://host:port/control

  std::string dir_;
  std::string config_path_;
  std::unique_ptr<e2e::DaemonProcess> daemon_;
};

// GET path; the parsed body, or null when the status is not 200.
Json GetJson(int port, const std::string& path);
int PostRun(int port, const std::string& patrol);
// Polls /api/v1/ice/latest until a measurement with an id above after_id appears.
Json WaitForMeasurement(const e2e::DaemonProcess& d, std::int64_t after_id,
                        std::chrono::seconds timeout);
Json LastRun(int port);

}  // namespace icewatch::e2e_camsim
