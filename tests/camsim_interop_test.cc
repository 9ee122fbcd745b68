// Interop: clients nobody here wrote read icewatch-camsim. The npm `onvif` package connects,
// reads profiles, stream URI and PTZ status, and moves the camera; ffprobe and OpenCV's FFmpeg
// backend read the RTSP/H.264 stream.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "tests/camsim_http.h"
#include "tests/camsim_process.h"

namespace icewatch::testing {
namespace {

std::string RunCommand(const std::string& command, int* exit_code) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

nlohmann::json ControlStatus(const CamsimCamera& cam) {
  const HttpResult r = HttpRequest("GET", cam.control + "/status");
  return nlohmann::json::parse(r.body);
}

TEST(CamsimInterop, NpmOnvifConnectsReadsAndMoves) {
  const std::string dir = std::string(ICEWATCH_SOURCE_DIR) + "/tests/interop";
  ASSERT_TRUE(std::filesystem::exists(dir + "/node_modules/onvif"))
      << "the npm onvif package is missing: run scripts/bootstrap (npm install in " << dir << ")";
  CamsimProcess camsim;
  const CamsimCamera& cam = camsim.cameras().at(0);
  int code = 0;
  // Target in the generic space: pan x 0.5 = 90 deg; tilt y 0.2 -> -5 + 0.6 * 95 = 52 deg.
  const std::string out = RunCommand("node " + dir + "/onvif_client.js " + cam.onvif + " " +
                                         kCamsimUser + " " + kCamsimPassword + " 0.5 0.2 0.4 2>&1",
                                     &code);
  ASSERT_EQ(code, 0) << out << "\ncamsim log:\n" << camsim.Log();
  const nlohmann::json j = nlohmann::json::parse(out.substr(out.rfind("{\"ok\"")));
  EXPECT_TRUE(j.at("ok").get<bool>());
  EXPECT_EQ(j.at("profiles"), nlohmann::json::array({"profile_1"}));
  EXPECT_EQ(j.at("stream_uri"), cam.rtsp);
  EXPECT_EQ(j.at("resolution"), nlohmann::json::array({1920, 1080}));
  EXPECT_NEAR(j.at("before").at("x").get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(j.at("after").at("x").get<double>(), 0.5, 1e-4);
  EXPECT_NEAR(j.at("after").at("y").get<double>(), 0.2, 1e-3);
  EXPECT_NEAR(j.at("after").at("zoom").get<double>(), 0.4, 1e-3);
  EXPECT_EQ(j.at("move_status").at("panTilt"), "IDLE");
  // The head really went there (camsim's own view, in degrees).
  const nlohmann::json s = ControlStatus(cam);
  EXPECT_NEAR(s["reported"]["pan_deg"].get<double>(), 90.0, 0.02);
  EXPECT_NEAR(s["reported"]["tilt_deg"].get<double>(), 52.0, 0.02);
}

TEST(CamsimInterop, FfprobeReadsH264At1080p) {
  CamsimProcess camsim;
  const CamsimCamera& cam = camsim.cameras().at(1);
  int code = 0;
  const std::string out = RunCommand(
      "timeout 40 ffprobe -v error -rtsp_transport tcp -analyzeduration 3000000 "
      "-select_streams v:0 -show_entries stream=codec_name,width,height -of json " +
          cam.rtsp + " 2>&1",
      &code);
  ASSERT_EQ(code, 0) << out << "\ncamsim log:\n" << camsim.Log();
  const nlohmann::json j = nlohmann::json::parse(out);
  ASSERT_EQ(j.at("streams").size(), 1u) << out;
  EXPECT_EQ(j["streams"][0]["codec_name"], "h264");
  EXPECT_EQ(j["streams"][0]["width"], 1920);
  EXPECT_EQ(j["streams"][0]["height"], 1080);
}

TEST(CamsimInterop, OpenCvReadsFrames) {
  CamsimProcess camsim;
  const CamsimCamera& cam = camsim.cameras().at(0);
  setenv("OPENCV_FFMPEG_CAPTURE_OPTIONS",
         "rtsp_transport;tcp|analyzeduration;1000000|probesize;500000", 1);
  cv::VideoCapture cap(
      cam.rtsp, cv::CAP_FFMPEG,
      {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, 15000, cv::CAP_PROP_READ_TIMEOUT_MSEC, 10000});
  ASSERT_TRUE(cap.isOpened()) << camsim.Log();
  cv::Mat frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(cap.read(frame)) << "frame " << i << "\n" << camsim.Log();
  }
  EXPECT_EQ(frame.cols, 1920);
  EXPECT_EQ(frame.rows, 1080);
  EXPECT_EQ(frame.type(), CV_8UC3);
  cv::Scalar mean, stddev;
  cv::meanStdDev(frame, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 10.0) << "a flat frame: nothing rendered";
}

}  // namespace
}  // namespace icewatch::testing
