// The production drivers against icewatch-camsim over loopback: normal operation, and for every
// fault camsim injects a typed error within the timeout and recovery when the fault ends.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "drivers/registry.h"
#include "drivers/rtsp/rtsp_frame_source.h"
#include "drivers/snapshot/snapshot_frame_source.h"
#include "drivers/wait_idle.h"
#include "tests/camsim_http.h"
#include "tests/camsim_process.h"

namespace icewatch::testing {
namespace {

using namespace std::chrono_literals;
using drivers::DriverError;
using drivers::ErrorKind;
using Steady = std::chrono::steady_clock;

constexpr auto kTimeout = 1500ms;  // the drivers' request timeout in these tests

class DriversCamsim : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { camsim_ = new CamsimProcess(); }
  static void TearDownTestSuite() {
    delete camsim_;
    camsim_ = nullptr;
  }
  void TearDown() override {
    Faults(R"({"http_500": false, "timeout": false, "slow_bytes_per_s": 0,
               "malformed_xml": false, "namespace": "", "auth_fail": false,
               "clock_skew_s": 0, "never_reach": false, "rtsp_stall": false,
               "rtsp_frozen": false})");
  }
  const CamsimCamera& cam() const { return camsim_->cameras().at(0); }
  void Faults(const std::string& json) const {
    const HttpResult r = HttpRequest("POST", cam().control + "/faults", json);
    ASSERT_EQ(r.status, 200) << r.body;
  }
  std::unique_ptr<drivers::PtzDriver> Make(const std::string& driver,
                                           const std::string& password = kCamsimPassword) const {
    drivers::CameraConnection c;
    c.camera_id = cam().id;
    c.driver = driver;
    c.url = driver == "onvif" ? cam().onvif : cam().http_base;
    c.user = kCamsimUser;
    c.password = password;
    c.options = {
        {"timeout_ms", kTimeout.count()}, {"connect_timeout_ms", 1000}, {"stream_uri", cam().rtsp}};
    return drivers::MakePtzDriver(c);
  }
  // Runs op, expects a DriverError of `kind`, and that it came within the timeout (+ slack).
  static void ExpectError(ErrorKind kind, const std::function<void()>& op, const char* what) {
    const auto start = Steady::now();
    try {
      op();
      ADD_FAILURE() << what << ": no error";
    } catch (const DriverError& e) {
      EXPECT_EQ(e.kind(), kind) << what << ": " << e.what();
      EXPECT_EQ(e.camera_id(), "cam-west");
    }
    EXPECT_LT(Steady::now() - start, kTimeout * 2 + 1s) << what << " blocked past its timeout";
  }
  static CamsimProcess* camsim_;
};
CamsimProcess* DriversCamsim::camsim_ = nullptr;

TEST_F(DriversCamsim, OnvifMovesAndWaitsUntilIdle) {
  auto d = Make("onvif");
  d->Connect();
  EXPECT_EQ(d->StreamUri(), cam().rtsp);
  const drivers::PtzPosition target{20.0, 10.0, 0.2};
  d->AbsoluteMove(target, 1.0);
  drivers::WaitIdleOptions o;
  o.timeout = 30s;
  const auto r = drivers::WaitUntilIdle(*d, o);
  ASSERT_NE(r.outcome, drivers::WaitIdleOutcome::kTimeout);
  EXPECT_NEAR(r.last_status->position.pan_deg, 20.0, 0.5);
  EXPECT_NEAR(r.last_status->position.tilt_deg, 10.0, 0.5);
  EXPECT_NEAR(r.last_status->position.zoom, 0.2, 0.02);
  const std::string token = d->SetPreset("drivers-test");
  EXPECT_FALSE(token.empty());
  bool found = false;
  for (const auto& p : d->GetPresets()) found |= p.token == token;
  EXPECT_TRUE(found);
}

TEST_F(DriversCamsim, IsapiMovesAndReadsBack) {
  auto d = Make("hikvision");
  d->Connect();
  d->AbsoluteMove({-15.0, 5.0, 0.0}, 1.0);
  drivers::WaitIdleOptions o;
  o.timeout = 30s;
  o.stable_for = 600ms;
  const auto r = drivers::WaitUntilIdle(*d, o);
  ASSERT_EQ(r.outcome, drivers::WaitIdleOutcome::kStable);  // ISAPI has no MoveStatus
  EXPECT_NEAR(r.last_status->position.pan_deg, -15.0, 0.2);
  EXPECT_NEAR(r.last_status->position.tilt_deg, 5.0, 0.2);
}

TEST_F(DriversCamsim, EachHttpFaultIsTypedBoundedAndRecovers) {
  struct Case {
    const char* fault;
    ErrorKind onvif;
    ErrorKind isapi;
  };
  const Case cases[] = {
      {R"({"http_500": true})", ErrorKind::kFault, ErrorKind::kFault},
      {R"({"timeout": true})", ErrorKind::kTimeout, ErrorKind::kTimeout},
      {R"({"slow_bytes_per_s": 40})", ErrorKind::kTimeout, ErrorKind::kTimeout},
      {R"({"malformed_xml": true})", ErrorKind::kMalformedReply, ErrorKind::kMalformedReply},
      {R"({"auth_fail": true})", ErrorKind::kAuth, ErrorKind::kAuth},
  };
  auto onvif = Make("onvif");
  auto isapi = Make("hikvision");
  onvif->Connect();
  isapi->Connect();
  for (const Case& c : cases) {
    SCOPED_TRACE(c.fault);
    Faults(c.fault);
    ExpectError(
        c.onvif, [&] { onvif->GetStatus(); }, "onvif GetStatus");
    ExpectError(
        c.isapi, [&] { isapi->GetStatus(); }, "isapi GetStatus");
    TearDown();  // fault off: both recover on the next call
    EXPECT_NO_THROW(onvif->GetStatus());
    EXPECT_NO_THROW(isapi->GetStatus());
  }
}

TEST_F(DriversCamsim, UnusualPrefixesAndClockSkewAreTolerated) {
  Faults(R"({"namespace": "renamed"})");
  EXPECT_NO_THROW(Make("onvif")->Connect());
  Faults(R"({"namespace": "undeclared"})");  // not namespace-well-formed; we match local names
  {
    auto d = Make("onvif");
    EXPECT_NO_THROW(d->Connect());
    EXPECT_NO_THROW(d->GetStatus());
  }
  TearDown();
  Faults(R"({"clock_skew_s": 3600})");  // WS-Security Created follows the camera's clock
  auto d = Make("onvif");
  EXPECT_NO_THROW(d->Connect());
  EXPECT_NO_THROW(d->GetStatus());
}

TEST_F(DriversCamsim, WrongPasswordIsAnAuthError) {
  ExpectError(
      ErrorKind::kAuth, [&] { Make("onvif", "wrong")->Connect(); }, "onvif");
  ExpectError(
      ErrorKind::kAuth, [&] { Make("hikvision", "wrong")->Connect(); }, "isapi");
}

TEST_F(DriversCamsim, NeverReachingHeadTimesOutWaitIdle) {
  auto d = Make("onvif");
  d->Connect();
  Faults(R"({"never_reach": true})");
  const auto before = d->GetStatus().position;
  d->AbsoluteMove({before.pan_deg + 40.0, before.tilt_deg, before.zoom}, 1.0);
  drivers::WaitIdleOptions o;
  o.timeout = 2500ms;
  o.stable_for = 5000ms;  // longer than the timeout: only IDLE could end the wait
  const auto start = Steady::now();
  const auto r = drivers::WaitUntilIdle(*d, o);
  EXPECT_EQ(r.outcome, drivers::WaitIdleOutcome::kTimeout);
  EXPECT_LT(Steady::now() - start, o.timeout + kTimeout + 500ms);
}

TEST_F(DriversCamsim, RebootIsSurvived) {
  auto d = Make("onvif");
  d->Connect();
  Faults(R"({"reboot": true, "reboot_s": 2})");
  bool failed = false;
  const auto start = Steady::now();
  while (Steady::now() - start < 20s) {
    try {
      d->GetStatus();
      if (failed) break;  // recovered
    } catch (const DriverError& e) {
      EXPECT_TRUE(e.kind() == ErrorKind::kUnreachable || e.kind() == ErrorKind::kTimeout ||
                  e.kind() == ErrorKind::kFault)
          << e.what();
      failed = true;
    }
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(failed) << "the reboot was never observed";
  EXPECT_NO_THROW(d->GetStatus());
  EXPECT_LT(Steady::now() - start, 15s);
}

TEST_F(DriversCamsim, SnapshotSourceDeliversFrames) {
  drivers::SnapshotOptions o;
  o.url = cam().snapshot;
  o.http.user = kCamsimUser;
  o.http.password = kCamsimPassword;
  o.interval = 300ms;
  o.watch.frozen_after = 0ms;
  drivers::SnapshotFrameSource source(cam().id, o);
  source.Start();
  const auto frame = source.FrameAfter(drivers::Clock::now(), 10s);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->image.cols, 1920);
  EXPECT_EQ(frame->image.rows, 1080);
}

TEST_F(DriversCamsim, RtspStallAndDropAreDetectedAndReconnected) {
  drivers::RtspOptions o;
  o.url = cam().rtsp;
  o.open_timeout = 5s;
  o.read_timeout = 2s;
  o.watch.stall_after = 2s;
  o.watch.frozen_after = 0ms;  // a still sim camera legitimately sends identical frames
  o.watch.reconnect.initial_backoff = 200ms;
  o.watch.reconnect.max_backoff = 1s;
  drivers::RtspFrameSource source(cam().id, o);
  source.Start();
  auto first = source.FrameAfter(drivers::Clock::now(), 15s);
  ASSERT_TRUE(first) << "no RTSP frame";
  EXPECT_EQ(first->image.cols, 1920);

  // Stall: no frame for stall_after -> stalled; frames resume after the fault ends.
  Faults(R"({"rtsp_stall": true})");
  const auto stall_start = Steady::now();
  bool stalled = false;
  while (Steady::now() - stall_start < 8s && !stalled) {
    stalled = source.Health().stalled || source.Health().reconnects > 0;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(stalled) << "stall not detected";
  EXPECT_LT(Steady::now() - stall_start, o.watch.stall_after + o.read_timeout + 2s);
  TearDown();
  EXPECT_TRUE(source.FrameAfter(drivers::Clock::now(), 15s)) << "no frames after the stall";

  // Drop: the server closes the session; the reader reconnects and frames resume.
  const auto reconnects = source.Health().reconnects;
  Faults(R"({"rtsp_drop": true})");
  const auto drop_start = Steady::now();
  bool resumed = false;
  while (Steady::now() - drop_start < 15s && !resumed) {
    resumed = source.Health().reconnects > reconnects &&
              source.FrameAfter(drivers::Clock::now(), 1s).has_value();
  }
  EXPECT_TRUE(resumed) << "not reconnected after the drop";
  EXPECT_LT(Steady::now() - drop_start, o.read_timeout + o.open_timeout + 4s);
  source.Stop();
}

// Runs `icewatch probe ... --json`; returns the exit code and the parsed report.
int Probe(const std::string& args, nlohmann::json* report) {
  const std::string pw = ::testing::TempDir() + "/drivers_probe_password";
  std::ofstream(pw) << kCamsimPassword << "\n";
  const std::string cmd = std::string(ICEWATCH_BIN_DIR) + "/icewatch probe " + args +
                          " --user admin --password-file " + pw + " --json 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return -1;
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = fread(buf, 1, sizeof(buf), p)) > 0;) out.append(buf, n);
  const int status = pclose(p);
  *report = nlohmann::json::parse(out, nullptr, /*allow_exceptions=*/false);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const nlohmann::json* Step(const nlohmann::json& report, const std::string& name) {
  if (!report.is_object() || !report.contains("steps")) return nullptr;
  for (const auto& s : report.at("steps")) {
    if (s.value("step", "") == name) return &s;
  }
  return nullptr;
}

TEST_F(DriversCamsim, ProbeWorksForOnvifAndIsapi) {
  nlohmann::json r;
  ASSERT_EQ(Probe("--driver onvif --url " + cam().onvif, &r), 0) << r.dump(2);
  EXPECT_EQ(Step(r, "stream_uri")->at("result"), cam().rtsp);
  EXPECT_EQ(Step(r, "frame")->at("result").at("width"), 1920);
  EXPECT_TRUE(Step(r, "device")->at("result").at("pan_tilt_space").at("degrees").get<bool>());

  ASSERT_EQ(Probe("--driver hikvision --url " + cam().http_base + " --frame snapshot", &r), 0)
      << r.dump(2);
  EXPECT_EQ(Step(r, "frame")->at("result").at("height"), 1080);
  EXPECT_TRUE(Step(r, "status")->at("ok").get<bool>());
}

TEST_F(DriversCamsim, ProbeNamesTheFailedStep) {
  nlohmann::json r;
  Faults(R"({"auth_fail": true})");
  EXPECT_EQ(Probe("--driver onvif --url " + cam().onvif, &r), 1);
  const nlohmann::json* connect = Step(r, "connect");
  ASSERT_NE(connect, nullptr) << r.dump(2);
  EXPECT_EQ(connect->at("error").at("kind"), "auth");
  EXPECT_NE(connect->at("error").at("diagnosis").get<std::string>().find("wrong user or password"),
            std::string::npos);
  TearDown();
  EXPECT_EQ(Probe("--driver onvif --url http://127.0.0.1:1/", &r), 1);
  EXPECT_EQ(Step(r, "connect")->at("error").at("kind"), "unreachable");
}

}  // namespace
}  // namespace icewatch::testing
