// Each injected fault of icewatch-camsim can be switched on at runtime and is observed by a
// client (libcurl, pugixml, OpenCV), and the camera recovers when it is switched off.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <pugixml.hpp>
#include <string>
#include <thread>

#include "tests/camsim_http.h"
#include "tests/camsim_process.h"
#include "tools/camsim/wsse.h"

namespace icewatch::testing {
namespace {

constexpr const char* kGetStatus =
    "<GetStatus xmlns=\"http://www.onvif.org/ver20/ptz/wsdl\"><ProfileToken>profile_1"
    "</ProfileToken></GetStatus>";
constexpr const char* kGetDeviceInformation =
    "<GetDeviceInformation xmlns=\"http://www.onvif.org/ver10/device/wsdl\"/>";
constexpr const char* kGetDateTime =
    "<GetSystemDateAndTime xmlns=\"http://www.onvif.org/ver10/device/wsdl\"/>";

std::string AbsoluteMoveXml(double x, double y, double zoom) {
  return "<AbsoluteMove xmlns=\"http://www.onvif.org/ver20/ptz/wsdl\"><ProfileToken>profile_1"
         "</ProfileToken><Position><PanTilt xmlns=\"http://www.onvif.org/ver10/schema\" x=\"" +
         std::to_string(x) + "\" y=\"" + std::to_string(y) +
         "\"/><Zoom xmlns=\"http://www.onvif.org/ver10/schema\" x=\"" + std::to_string(zoom) +
         "\"/></Position></AbsoluteMove>";
}

// One camsim for the whole suite: starting it costs a renderer set-up per process.
class CamsimFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { camsim_ = new CamsimProcess(); }
  static void TearDownTestSuite() {
    delete camsim_;
    camsim_ = nullptr;
  }
  void TearDown() override {  // every test leaves the camera healthy
    Faults(R"({"http_500": false, "timeout": false, "slow_bytes_per_s": 0,
               "malformed_xml": false, "namespace": "", "auth_fail": false,
               "clock_skew_s": 0, "never_reach": false, "rtsp_stall": false,
               "rtsp_frozen": false})");
  }

  const CamsimCamera& cam() const { return camsim_->cameras().at(0); }
  std::string Ptz() const { return cam().http_base + "/onvif/ptz_service"; }
  std::string Device() const { return cam().onvif; }

  nlohmann::json Faults(const std::string& json) const {
    const HttpResult r = HttpRequest("POST", cam().control + "/faults", json);
    EXPECT_EQ(r.status, 200) << r.body;
    return r.status == 200 ? nlohmann::json::parse(r.body) : nlohmann::json();
  }
  nlohmann::json Status() const {
    return nlohmann::json::parse(HttpRequest("GET", cam().control + "/status").body);
  }
  std::string Soap(const std::string& url, const std::string& op, long* status,
                   double timeout_s = 10.0) const {
    return PostSoap(url, op, kCamsimUser, kCamsimPassword, status, timeout_s);
  }
  HttpOptions Digest(double timeout_s = 10.0) const {
    return {kCamsimUser, kCamsimPassword, timeout_s};
  }

  static CamsimProcess* camsim_;
};
CamsimProcess* CamsimFaults::camsim_ = nullptr;

TEST_F(CamsimFaults, ControlRejectsUnknownFaultNamingIt) {
  const HttpResult r = HttpRequest("POST", cam().control + "/faults", R"({"explode": true})");
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("explode"), std::string::npos) << r.body;
  const HttpResult g = HttpRequest("GET", cam().control + "/faults");
  EXPECT_EQ(nlohmann::json::parse(g.body).at("http_500"), false);
}

TEST_F(CamsimFaults, Http500OnSoapAndIsapi) {
  long status = 0;
  Soap(Ptz(), kGetStatus, &status);
  EXPECT_EQ(status, 200);
  Faults(R"({"http_500": true})");
  const std::string body = Soap(Ptz(), kGetStatus, &status);
  EXPECT_EQ(status, 500);
  EXPECT_NE(body.find("Fault"), std::string::npos);
  EXPECT_EQ(HttpRequest("GET", cam().isapi + "/PTZCtrl/channels/1/status", {}, Digest()).status,
            500);
  Faults(R"({"http_500": false})");
  Soap(Ptz(), kGetStatus, &status);
  EXPECT_EQ(status, 200);
}

TEST_F(CamsimFaults, TimeoutHoldsTheReplyUntilSwitchedOff) {
  Faults(R"({"timeout": true})");
  HttpOptions o;
  o.timeout_s = 1.0;
  const HttpResult r = HttpRequest("POST", Device(), SoapRequestXml(kGetDateTime), o);
  EXPECT_EQ(r.curl_code, 28) << "expected CURLE_OPERATION_TIMEDOUT, got a reply " << r.status;
  Faults(R"({"timeout": false})");
  long status = 0;
  Soap(Device(), kGetDateTime, &status);
  EXPECT_EQ(status, 200);
}

TEST_F(CamsimFaults, SlowRepliesDribble) {
  long status = 0;
  const std::string fast = Soap(Device(), kGetDeviceInformation, &status);
  ASSERT_EQ(status, 200);
  const double rate = 400.0;  // bytes per second
  Faults(R"({"slow_bytes_per_s": 400})");
  HttpOptions o;
  o.timeout_s = 20.0;
  const HttpResult r = HttpRequest(
      "POST", Device(), SoapRequestXml(kGetDeviceInformation, kCamsimUser, kCamsimPassword), o);
  ASSERT_EQ(r.curl_code, 0);
  EXPECT_EQ(r.body.size(), fast.size());
  // A lower bound only: the reply cannot arrive faster than the dribble rate allows.
  EXPECT_GT(r.elapsed_s, 0.8 * static_cast<double>(fast.size()) / rate);
}

TEST_F(CamsimFaults, MalformedXmlDoesNotParse) {
  Faults(R"({"malformed_xml": true})");
  long status = 0;
  const std::string body = Soap(Ptz(), kGetStatus, &status);
  EXPECT_EQ(status, 200);
  pugi::xml_document doc;
  EXPECT_FALSE(doc.load_string(body.c_str())) << body;
}

TEST_F(CamsimFaults, NamespacePrefixesRenamedOrUndeclared) {
  Faults(R"({"namespace": "renamed"})");
  long status = 0;
  std::string body = Soap(Ptz(), kGetStatus, &status);
  EXPECT_EQ(status, 200);
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_string(body.c_str()));
  EXPECT_EQ(body.find("<tt:"), std::string::npos);
  EXPECT_NE(body.find("xmlns:ns4=\"http://www.onvif.org/ver10/schema\""), std::string::npos);
  EXPECT_NE(body.find("<ns4:PanTilt"), std::string::npos) << body;

  Faults(R"({"namespace": "undeclared"})");
  body = Soap(Ptz(), kGetStatus, &status);
  EXPECT_NE(body.find("<tx:PanTilt"), std::string::npos) << body;
  EXPECT_EQ(body.find("xmlns:tx="), std::string::npos) << "the prefix must stay undeclared";
}

TEST_F(CamsimFaults, AuthFailRejectsGoodCredentials) {
  long status = 0;
  Soap(Ptz(), kGetStatus, &status);
  ASSERT_EQ(status, 200);
  EXPECT_EQ(HttpRequest("GET", cam().snapshot, {}, Digest()).status, 200);
  Faults(R"({"auth_fail": true})");
  const std::string body = Soap(Ptz(), kGetStatus, &status);
  EXPECT_EQ(status, 400);
  EXPECT_NE(body.find("ter:NotAuthorized"), std::string::npos) << body;
  const HttpResult r = HttpRequest("GET", cam().snapshot, {}, Digest());
  EXPECT_EQ(r.status, 401);
  EXPECT_NE(r.www_authenticate.find("Digest"), std::string::npos);
  // The unauthenticated date/time stays available.
  Soap(Device(), kGetDateTime, &status);
  EXPECT_EQ(status, 200);
}

TEST_F(CamsimFaults, WrongPasswordAndStaleCreatedAreNotAuthorized) {
  long status = 0;
  std::string body = PostSoap(Ptz(), kGetStatus, kCamsimUser, "wrong", &status);
  EXPECT_EQ(status, 400);
  EXPECT_NE(body.find("ter:NotAuthorized"), std::string::npos);
  HttpOptions o;
  const HttpResult r = HttpRequest(
      "POST", Ptz(), SoapRequestXml(kGetStatus, kCamsimUser, kCamsimPassword, -30.0), o);
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("stale"), std::string::npos) << r.body;
  // No credentials at all: a digest challenge.
  const HttpResult none = HttpRequest("POST", Ptz(), SoapRequestXml(kGetStatus), o);
  EXPECT_EQ(none.status, 401);
  EXPECT_NE(none.www_authenticate.find("qop=\"auth\""), std::string::npos);
  // HTTP digest instead of WS-Security is accepted too.
  const HttpResult digest = HttpRequest("POST", Ptz(), SoapRequestXml(kGetStatus), Digest());
  EXPECT_EQ(digest.status, 200) << digest.body;
}

TEST_F(CamsimFaults, ClockSkewShiftsDeviceTimeAndStalesTokens) {
  Faults(R"({"clock_skew_s": 3600})");
  long status = 0;
  const std::string body = Soap(Device(), kGetDateTime, &status);
  ASSERT_EQ(status, 200);
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_string(body.c_str()));
  const int hour = doc.select_node(
                          "//*[local-name()='UTCDateTime']/*[local-name()='Time']/"
                          "*[local-name()='Hour']")
                       .node()
                       .text()
                       .as_int(-1);
  const std::time_t now = std::time(nullptr) + 3600;
  std::tm tm{};
  gmtime_r(&now, &tm);
  EXPECT_TRUE(hour == tm.tm_hour || hour == (tm.tm_hour + 23) % 24) << body;
  // A client that ignores the device clock now sends a stale Created.
  Soap(Ptz(), kGetStatus, &status);
  EXPECT_EQ(status, 400);
  // One that follows it is accepted.
  HttpOptions o;
  const HttpResult r = HttpRequest(
      "POST", Ptz(), SoapRequestXml(kGetStatus, kCamsimUser, kCamsimPassword, 3600.0), o);
  EXPECT_EQ(r.status, 200) << r.body;
}

TEST_F(CamsimFaults, NeverReachStaysMovingShortOfTarget) {
  Faults(R"({"never_reach": true})");
  long status = 0;
  Soap(Ptz(), AbsoluteMoveXml(-0.2, -0.5, 0.0), &status);  // pan -36 deg: 0.3 s at 120 deg/s
  ASSERT_EQ(status, 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  nlohmann::json s = Status();
  EXPECT_TRUE(s["moving"].get<bool>()) << s;
  EXPECT_GT(std::abs(s["reported"]["pan_deg"].get<double>() + 36.0), 1.0) << s;
  Faults(R"({"never_reach": false})");
  Soap(Ptz(), AbsoluteMoveXml(-0.2, -0.5, 0.0), &status);
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  s = Status();
  EXPECT_FALSE(s["moving"].get<bool>()) << s;
  EXPECT_NEAR(s["reported"]["pan_deg"].get<double>(), -36.0, 0.02) << s;
}

}  // namespace
}  // namespace icewatch::testing

namespace icewatch::testing {
namespace {

std::string RunCamsim(const std::string& args, int* exit_code) {
  const std::string cmd = std::string(ICEWATCH_BIN_DIR) + "/icewatch-camsim " + args + " 2>&1";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[1024];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

TEST(CamsimStart, FaultsFileAppliesAtStart) {
  char path[] = "/tmp/camsim-faults-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const std::string json = R"({"cam-east": {"http_500": true, "clock_skew_s": 7}})";
  ASSERT_EQ(write(fd, json.data(), json.size()), static_cast<ssize_t>(json.size()));
  close(fd);
  CamsimProcess camsim({"--faults", path});
  unlink(path);
  const auto& east = camsim.cameras().at(1);
  ASSERT_EQ(east.id, "cam-east");
  const nlohmann::json f = nlohmann::json::parse(HttpRequest("GET", east.control + "/faults").body);
  EXPECT_EQ(f.at("http_500"), true);
  EXPECT_EQ(f.at("clock_skew_s"), 7.0);
  long status = 0;
  PostSoap(east.onvif, kGetDateTime, {}, {}, &status);
  EXPECT_EQ(status, 500);
  PostSoap(camsim.cameras().at(0).onvif, kGetDateTime, {}, {}, &status);
  EXPECT_EQ(status, 200) << "cam-west has no faults";
}

TEST(CamsimStart, BadArgumentsExit2NamingThem) {
  int code = 0;
  std::string out = RunCamsim("--scenario /nonexistent/s.json", &code);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("/nonexistent/s.json"), std::string::npos) << out;
  out = RunCamsim(std::string("--scenario ") + ICEWATCH_SHARED_DIR +
                      "/scenarios/reservoir-a.json --time-scale -3",
                  &code);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("--time-scale"), std::string::npos) << out;
  out = RunCamsim(
      std::string("--scenario ") + ICEWATCH_SHARED_DIR + "/scenarios/reservoir-a.json --bogus 1",
      &code);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("bogus"), std::string::npos) << out;
}

}  // namespace
}  // namespace icewatch::testing
