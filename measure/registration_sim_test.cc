// Pose refinement against the simulator: the same station rendered at two slightly different true
// pointings; registration on the land must recover the known difference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>

#include "measure/registration.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::measure {
namespace {

const std::string kScenario = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

struct Case {
  int camera;
  double zoom;
  double dpan, dtilt, droll;  // true frame pointing minus keyframe pointing, degrees
};

class RegistrationSim : public ::testing::TestWithParam<Case> {};

TEST_P(RegistrationSim, RecoversKnownPointingChange) {
  const Case c = GetParam();
  const sim::Scenario scenario = sim::LoadScenario(kScenario);
  sim::RenderOptions ro;
  ro.noise_seed = 5;
  const sim::Renderer renderer(scenario, ro);
  // Full sensor resolution: at half resolution (twice the pixel pitch) the shore strip had too
  // little structure and ECC missed by up to 0.2 deg.
  const auto& cam = scenario.cameras.at(static_cast<size_t>(c.camera));
  // Aim across the reservoir at the far shore so land fills the upper part of the frame.
  const Eigen::Vector2d centre(0.0, 0.0);
  const Eigen::Vector2d d = centre - cam.enu.head<2>();
  const double range = d.norm() * 1.6;
  sim::TruePointing key_true;
  key_true.azimuth_deg = std::atan2(d.x(), d.y()) * 180.0 / M_PI;
  key_true.depression_deg = std::atan2(cam.enu.z() - scenario.surface_up_m, range) * 180.0 / M_PI;
  key_true.roll_deg = cam.truth.roll_deg;
  key_true.zoom = c.zoom;
  sim::TruePointing frame_true = key_true;
  frame_true.azimuth_deg += c.dpan;
  frame_true.depression_deg += c.dtilt;
  frame_true.roll_deg += c.droll;
  const auto t = scenario.ice.at(2).from + std::chrono::hours(12);
  const auto key = renderer.Render(cam, key_true, t);
  const auto frame = renderer.Render(cam, frame_true, t + std::chrono::seconds(40));

  cv::Mat key_gray, frame_gray;
  cv::cvtColor(key.image, key_gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame.image, frame_gray, cv::COLOR_BGR2GRAY);
  // Land only (no sky gradient, no moving water), kept off the shoreline by a few pixels.
  cv::Mat1b land = key.truth_mask == sim::kMaskLand;
  cv::erode(land, land, cv::Mat(), cv::Point(-1, -1), 4);
  ASSERT_GT(cv::countNonZero(land), 0.05 * land.total());

  const auto k = sim::TrueIntrinsicsAt(cam, c.zoom);
  const PinholeIntrinsics pin{k.f_px, k.f_px, k.cx, k.cy};
  const Pointing key_pointing{key_true.azimuth_deg, key_true.depression_deg, key_true.roll_deg};
  const ImageMotion m = EstimateImageMotion(key_gray, frame_gray, land, pin);
  ASSERT_TRUE(m.ok) << m.failure;
  // The head reports the keyframe's pose: the whole change is what refinement must find.
  const PoseCorrection corr = MotionToPoseCorrection(m, pin, key_pointing, key_pointing);
  ASSERT_TRUE(corr.accepted) << corr.reason;
  EXPECT_NEAR(corr.dpan_deg, c.dpan, 0.003);
  EXPECT_NEAR(corr.dtilt_deg, c.dtilt, 0.003);
  // Roll is seen only through the image rotation of a thin shore strip (measured 0.5-2.5 mdeg
  // off); its effect on edge pixels is tiny (5 mdeg turns a pixel 960 px out by 0.08 px).
  EXPECT_NEAR(corr.droll_deg, c.droll, 0.006);
  EXPECT_GT(corr.quality, 0.8);
  std::printf("camera %d zoom %.2f: errors pan %.4f tilt %.4f roll %.4f mdeg, %s, quality %.3f\n",
              c.camera, c.zoom, 1e3 * (corr.dpan_deg - c.dpan), 1e3 * (corr.dtilt_deg - c.dtilt),
              1e3 * (corr.droll_deg - c.droll), m.method.c_str(), corr.quality);
}

INSTANTIATE_TEST_SUITE_P(Stations, RegistrationSim,
                         ::testing::Values(Case{0, 0.25, 0.06, -0.035, 0.0},
                                           Case{1, 0.5, -0.04, 0.025, 0.01}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return "camera" + std::to_string(i.param.camera) + "_zoom" +
                                  std::to_string(static_cast<int>(100 * i.param.zoom));
                         });

}  // namespace
}  // namespace icewatch::measure
