#include "tools/camsim/render_command.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace icewatch::tools {
namespace {

const std::string kScenario = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

struct Result {
  int code;
  std::string out, err;
};

Result RunRender(const std::vector<std::string>& args) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = RunRenderCommand(args);
  return {code, testing::internal::GetCapturedStdout(), testing::internal::GetCapturedStderr()};
}

std::vector<std::string> Base() {
  return {"--scenario", kScenario, "--camera", "cam-east", "--pan", "-10", "--tilt", "4",
          "--zoom", "0.2", "--time", "2026-12-21T10:00:00Z"};
}

TEST(RenderCommandTest, ExactRenderWritesImageMaskAndTruePointing) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("icewatch_render_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto args = Base();
  const std::string image = (dir / "f.png").string(), mask = (dir / "m.png").string();
  args.insert(args.end(), {"--image", image, "--truth-mask", mask, "--exact"});
  const Result r = RunRender(args);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // cam-east truth: pan zero 357.5, tilt offset -0.2, roll -0.1; --exact: no head errors.
  EXPECT_NEAR(j["true_pointing"]["azimuth_deg"].get<double>(), 347.5, 1e-9);
  EXPECT_NEAR(j["true_pointing"]["depression_deg"].get<double>(), 3.8, 1e-9);
  EXPECT_NEAR(j["true_pointing"]["roll_deg"].get<double>(), -0.1, 1e-12);
  EXPECT_EQ(j["ice_epoch"], "2026-12-20T00:00:00Z");
  const cv::Mat img = cv::imread(image, cv::IMREAD_UNCHANGED);
  const cv::Mat m = cv::imread(mask, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(img.size(), cv::Size(1920, 1080));
  ASSERT_EQ(m.type(), CV_8U);
  double lo, hi;
  cv::minMaxLoc(m, &lo, &hi);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 3.0);
  const double ice = j["mask_fractions"]["ice"].get<double>();
  EXPECT_NEAR(ice, cv::countNonZero(m == 3) / static_cast<double>(m.total()), 1e-12);
  EXPECT_GT(ice, 0.05);
  std::filesystem::remove_all(dir);
}

TEST(RenderCommandTest, DefaultRenderAddsHeadErrors) {
  const Result r = RunRender(Base());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double az = j["true_pointing"]["azimuth_deg"].get<double>();
  EXPECT_NE(az, 347.5);
  EXPECT_NEAR(az, 347.5, 4 * 0.05 + 0.04 + 0.015);
  EXPECT_NEAR(j["pointing_error"]["pan_deg"].get<double>(), az - 347.5, 1e-9);
}

TEST(RenderCommandTest, BadArgumentsExitTwoNamingThem) {
  auto with = [](const std::string& name, const std::string& value) {
    auto a = Base();
    for (std::size_t i = 0; i + 1 < a.size(); ++i) {
      if (a[i] == name) a[i + 1] = value;
    }
    return a;
  };
  Result r = RunRender(with("--zoom", "1.5"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--zoom"), std::string::npos);
  r = RunRender(with("--camera", "cam-north"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cam-north"), std::string::npos);
  EXPECT_NE(r.err.find("cam-west"), std::string::npos);  // lists the known ones
  r = RunRender(with("--time", "tomorrow"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--time"), std::string::npos);
  r = RunRender(with("--tilt", "-30"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--tilt"), std::string::npos);
  r = RunRender(with("--pan", "east"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--pan"), std::string::npos);
  r = RunRender(with("--scenario", "/nonexistent/x.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/nonexistent/x.json"), std::string::npos);
  auto unknown = Base();
  unknown.insert(unknown.end(), {"--colour", "red"});
  r = RunRender(unknown);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("colour"), std::string::npos);
  r = RunRender({"--camera", "cam-west"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--scenario"), std::string::npos);
}

}  // namespace
}  // namespace icewatch::tools
