#include "tests/e2e_camsim/camsim_site.h"

#include <httplib.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

namespace icewatch::e2e_camsim {

using SteadyClock = std::chrono::steady_clock;

std::string ScenarioPath() {
  return std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";
}

double TruthAreaAt(const std::string& t) {
  std::ifstream in(ScenarioPath());
  Json s = Json::parse(in);
  double truth = -1;
  for (const auto& e : s.at("ice")) {
    if (e.at("from").get<std::string>() <= t) truth = e.at("truth_area_m2").get<double>();
  }
  return truth;
}

namespace {

namespace fs = std::filesystem;

// The shared simulator and calibration, set up once per test process.
class CamsimEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string dir = std::string(ICEWATCH_BIN_DIR) + "/../e2e_camsim";
    calibration = dir + "/calibration.json";
    const std::string tool = std::string(ICEWATCH_BIN_DIR) + "/icewatch";
    std::error_code ec;
    fs::create_directories(dir, ec);
    const auto made = fs::last_write_time(calibration, ec);
    const bool fresh =
        !ec && made > fs::last_write_time(ScenarioPath()) && made > fs::last_write_time(tool);
    if (!fresh) {
      // Written aside and renamed: parallel ctest processes never read a half-written file.
      const std::string tmp = calibration + "." + std::to_string(getpid());
      const std::string cmd = tool + " calibrate --scenario '" + ScenarioPath() + "' --out '" +
                              tmp + "' >/dev/null 2>&1";
      if (std::system(cmd.c_str()) != 0) {
        error = "failed: " + cmd;
        return;
      }
      fs::rename(tmp, calibration);
    }
    try {
      // 2 fps: each 1080p frame costs the simulator ~0.1 s of CPU on a shared 2-core machine.
      camsim = std::make_unique<testing::CamsimProcess>(
          std::vector<std::string>{"--time", kSceneTime, "--fps", "2"}, 60.0);
    } catch (const std::exception& e) {
      error = std::string("icewatch-camsim did not start: ") + e.what();
    }
  }
  void TearDown() override { camsim.reset(); }

  std::unique_ptr<testing::CamsimProcess> camsim;
  std::string calibration;
  std::string error;
};

CamsimEnvironment* const g_env =
    static_cast<CamsimEnvironment*>(::testing::AddGlobalTestEnvironment(new CamsimEnvironment));

}  // namespace

testing::CamsimProcess& CamsimSiteTest::camsim() { return *g_env->camsim; }

void CamsimSiteTest::SetUp() {
  ASSERT_TRUE(g_env->error.empty()) << g_env->error;
  ASSERT_TRUE(g_env->camsim && g_env->camsim->Running())
      << "icewatch-camsim died:\n"
      << (g_env->camsim ? g_env->camsim->Log() : "");
}

Json CamsimSiteTest::DemoConfig(const std::string& dir, int max_stations) {
  std::map<std::string, std::string> urls;
  for (const auto& sc : camsim().cameras()) urls[sc.id] = sc.onvif;
  return e2e::DemoSiteConfig(dir, urls, g_env->calibration, max_stations, kToken,
                             testing::kCamsimPassword);
}

void CamsimSiteTest::StartDaemon(const std::string& name, const Json& config) {
  daemon_ = std::make_unique<e2e::DaemonProcess>(dir_);
  config_path_ = daemon_->WriteConfig(config);
  ASSERT_TRUE(daemon_->Start(config_path_, {}, std::chrono::seconds(30))) << name << ":\n"
                                                                          << daemon_->Log();
}

std::string CamsimSiteTest::CameraControl(const std::string& id) const {
  for (const auto& c : camsim().cameras()) {
    if (c.id == id) return c.control;
  }
  return {};
}

Json GetJson(int port, const std::string& path) {
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(10, 0);
  auto r = c.Get(path.c_str());
  if (!r || r->status != 200) return nullptr;
  return Json::parse(r->body, nullptr, false);
}

int PostRun(int port, const std::string& patrol) {
  httplib::Client c("127.0.0.1", port);
  httplib::Headers h = {{"Authorization", std::string("Bearer ") + kToken}};
  auto r = c.Post(("/api/v1/patrols/" + patrol + "/run").c_str(), h, "", "application/json");
  return r ? r->status : -1;
}

Json WaitForMeasurement(const e2e::DaemonProcess& d, std::int64_t after_id,
                        std::chrono::seconds timeout) {
  const auto deadline = SteadyClock::now() + timeout;
  while (SteadyClock::now() < deadline) {
    Json m = GetJson(d.port(), "/api/v1/ice/latest");
    if (m.is_object() && m.value("id", std::int64_t{0}) > after_id) return m;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return nullptr;
}

Json LastRun(int port) {
  Json p = GetJson(port, "/api/v1/patrols");
  if (!p.is_object()) return nullptr;
  return p["patrols"][0]["last_run"];
}

}  // namespace icewatch::e2e_camsim
