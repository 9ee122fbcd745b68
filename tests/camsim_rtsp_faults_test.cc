// RTSP faults (stall, frozen, drop) and the reboot, observed by OpenCV's FFmpeg client and
// libcurl.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>

#include "tests/camsim_http.h"
#include "tests/camsim_process.h"

namespace icewatch::testing {
namespace {

using std::chrono::steady_clock;

double Since(steady_clock::time_point t0) {
  return std::chrono::duration<double>(steady_clock::now() - t0).count();
}

class CamsimRtspFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("OPENCV_FFMPEG_CAPTURE_OPTIONS",
           "rtsp_transport;tcp|analyzeduration;1000000|probesize;500000", 1);
    camsim_ = new CamsimProcess();
  }
  static void TearDownTestSuite() {
    delete camsim_;
    camsim_ = nullptr;
  }
  void TearDown() override { Faults(R"({"rtsp_stall": false, "rtsp_frozen": false})"); }
  const CamsimCamera& cam() const { return camsim_->cameras().at(0); }
  void Faults(const std::string& json) const {
    const HttpResult r = HttpRequest("POST", cam().control + "/faults", json);
    ASSERT_EQ(r.status, 200) << r.body;
  }
  nlohmann::json Status() const {
    return nlohmann::json::parse(HttpRequest("GET", cam().control + "/status").body);
  }
  void Move(double pan_deg) const {
    const std::string op =
        "<AbsoluteMove xmlns=\"http://www.onvif.org/ver20/ptz/wsdl\"><ProfileToken>profile_1"
        "</ProfileToken><Position><PanTilt xmlns=\"http://www.onvif.org/ver10/schema\" x=\"" +
        std::to_string(pan_deg / 180.0) + "\" y=\"0.2\"/></Position></AbsoluteMove>";
    long status = 0;
    PostSoap(cam().http_base + "/onvif/ptz_service", op, kCamsimUser, kCamsimPassword, &status);
    ASSERT_EQ(status, 200);
  }
  static std::unique_ptr<cv::VideoCapture> Open(const std::string& url, int read_timeout_ms) {
    return std::make_unique<cv::VideoCapture>(
        url, cv::CAP_FFMPEG,
        std::vector<int>{cv::CAP_PROP_OPEN_TIMEOUT_MSEC, 15000, cv::CAP_PROP_READ_TIMEOUT_MSEC,
                         read_timeout_ms});
  }
  // Reads frames for seconds (keeping the client's buffer drained); returns the last.
  static cv::Mat ReadFor(cv::VideoCapture* cap, double seconds) {
    cv::Mat frame, last;
    const auto t0 = steady_clock::now();
    while (Since(t0) < seconds && cap->read(frame)) last = frame.clone();
    return last;
  }
  static double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
    cv::Mat d;
    cv::absdiff(a, b, d);
    const cv::Scalar m = cv::mean(d);
    return (m[0] + m[1] + m[2]) / 3.0;
  }

  static CamsimProcess* camsim_;
};
CamsimProcess* CamsimRtspFaults::camsim_ = nullptr;

TEST_F(CamsimRtspFaults, StallStopsFramesThenRecovers) {
  auto cap = Open(cam().rtsp, 3000);
  ASSERT_TRUE(cap->isOpened()) << camsim_->Log();
  cv::Mat frame;
  ASSERT_TRUE(cap->read(frame));
  Faults(R"({"rtsp_stall": true})");
  // Frames already in flight may still arrive; then reads must stop succeeding.
  const auto t0 = steady_clock::now();
  while (cap->read(frame) && Since(t0) < 15.0) {
  }
  EXPECT_LT(Since(t0), 15.0) << "frames kept coming while stalled";
  Faults(R"({"rtsp_stall": false})");
  auto again = Open(cam().rtsp, 5000);
  ASSERT_TRUE(again->isOpened());
  EXPECT_TRUE(again->read(frame));
}

TEST_F(CamsimRtspFaults, FrozenRepeatsOneFrameWhileTheHeadMoves) {
  Move(0.0);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  auto cap = Open(cam().rtsp, 5000);
  ASSERT_TRUE(cap->isOpened()) << camsim_->Log();
  Faults(R"({"rtsp_frozen": true})");
  const cv::Mat a = ReadFor(cap.get(), 1.0);
  ASSERT_FALSE(a.empty());
  Move(90.0);  // a quarter turn: a completely different view
  const cv::Mat frozen = ReadFor(cap.get(), 2.0);
  ASSERT_FALSE(frozen.empty());
  EXPECT_LT(MeanAbsDiff(a, frozen), 2.0);
  Faults(R"({"rtsp_frozen": false})");
  const cv::Mat live = ReadFor(cap.get(), 2.0);
  ASSERT_FALSE(live.empty());
  EXPECT_GT(MeanAbsDiff(a, live), 5.0) << "the view should have changed after unfreezing";
}

TEST_F(CamsimRtspFaults, DropClosesTheSession) {
  auto cap = Open(cam().rtsp, 5000);
  ASSERT_TRUE(cap->isOpened()) << camsim_->Log();
  cv::Mat frame;
  ASSERT_TRUE(cap->read(frame));
  Faults(R"({"rtsp_drop": true})");
  const auto t0 = steady_clock::now();
  while (cap->read(frame) && Since(t0) < 15.0) {
  }
  EXPECT_LT(Since(t0), 10.0) << "the session stayed open after rtsp_drop";
  auto again = Open(cam().rtsp, 5000);
  ASSERT_TRUE(again->isOpened());
  EXPECT_TRUE(again->read(frame));
}

TEST_F(CamsimRtspFaults, RebootResetsPositionAndIsUnreachableForAWhile) {
  Move(30.0);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_NEAR(Status()["reported"]["pan_deg"].get<double>(), 30.0, 0.02);
  const std::string probe = cam().onvif;
  const std::string date =
      SoapRequestXml("<GetSystemDateAndTime xmlns=\"http://www.onvif.org/ver10/device/wsdl\"/>");
  HttpOptions o;
  o.timeout_s = 1.0;
  Faults(R"({"reboot": true, "reboot_s": 2})");
  const auto t0 = steady_clock::now();
  bool saw_down = false;
  while (Since(t0) < 1.5 && !saw_down) {
    saw_down = HttpRequest("POST", probe, date, o).curl_code == 7;  // CURLE_COULDNT_CONNECT
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(saw_down) << "the camera stayed reachable during its reboot";
  bool up = false;
  while (Since(t0) < 10.0 && !up) {
    const HttpResult r = HttpRequest("POST", probe, date, o);
    up = r.curl_code == 0 && r.status == 200;
    if (!up) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(up) << "the camera did not come back after its reboot\n" << camsim_->Log();
  EXPECT_GT(Since(t0), 1.5);
  EXPECT_NEAR(Status()["reported"]["pan_deg"].get<double>(), 0.0, 0.02)
      << "the position should reset on reboot";
}

}  // namespace
}  // namespace icewatch::testing
