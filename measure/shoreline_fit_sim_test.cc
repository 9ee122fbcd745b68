// The shoreline fit against the simulator: a view rendered at a known true pose (the measuring
// camera model set to the scenario's true installation, so the true pose is the answer), the fit
// started from a perturbed pose, must land on the true depression and roll.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <opencv2/imgproc.hpp>

#include "measure/shoreline_fit.h"
#include "measure/sim_camera_testing.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::measure {
namespace {

const std::string kScenario = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

struct Case {
  int camera;
  double target_e, target_n;  // aim, ENU
  double gsd_m;               // lateral footprint at the aim (sets the zoom)
  int epoch;                  // scenario ice epoch the frame is rendered in
  double daz, ddep, droll;    // start pose minus true pose, degrees
  double tolerance_px;        // depression error allowed, in this view's pixels
};

struct Fixture {
  sim::Scenario scenario = sim::LoadScenario(kScenario);
  Ring2 shoreline;
  Fixture() {
    for (const auto& p : scenario.reservoir) shoreline.push_back(p);
  }
};

const Fixture& Shared() {
  static const Fixture f;
  return f;
}

CameraView TrueView(const sim::ScenarioCamera& c, const Case& k, double surface_up_m,
                    sim::TruePointing* pointing) {
  const LensDatasheet lens = testing::LensOf(c);
  const MountOffsets mount = testing::TrueMount(c);
  const LensCalibration calib = testing::TrueLensCalibration(c);
  const AimResult aim =
      AimAtGroundPoint(c.enu, mount, lens, calib, {k.target_e, k.target_n, surface_up_m}, k.gsd_m);
  CameraView view;
  view.center_in_enu = c.enu;
  view.angles = ViewAnglesFromPtz(mount, aim.pan_deg, aim.tilt_deg);
  view.angles.roll_rad = DegToRad(c.truth.roll_deg);
  view.intrinsics = IntrinsicsAtZoom(lens, calib, aim.zoom);
  pointing->azimuth_deg = RadToDeg(view.angles.azimuth_rad);
  pointing->depression_deg = RadToDeg(view.angles.depression_rad);
  pointing->roll_deg = c.truth.roll_deg;
  pointing->zoom = aim.zoom;
  return view;
}

// The frame the camera sees at the true pointing, 6 h into the epoch (noise on, no truth mask).
cv::Mat RenderTrueFrame(const Fixture& fx, const sim::ScenarioCamera& cam,
                        const sim::TruePointing& truth, int epoch) {
  sim::RenderOptions ro;
  ro.noise_seed = 11;
  ro.truth_mask = false;
  const sim::Renderer renderer(fx.scenario, ro);
  const auto t = fx.scenario.ice.at(static_cast<std::size_t>(epoch)).from + std::chrono::hours(6);
  return renderer.Render(cam, truth, t).image;
}

class ShorelineFitSim : public ::testing::TestWithParam<Case> {};

TEST_P(ShorelineFitSim, RecoversTrueDepressionAndRoll) {
  const Case k = GetParam();
  const Fixture& fx = Shared();
  const auto& cam = fx.scenario.cameras.at(static_cast<std::size_t>(k.camera));
  sim::TruePointing truth;
  const CameraView true_view = TrueView(cam, k, fx.scenario.surface_up_m, &truth);
  const cv::Mat image = RenderTrueFrame(fx, cam, truth, k.epoch);

  CameraView start = true_view;
  start.angles.azimuth_rad += DegToRad(k.daz);
  start.angles.depression_rad += DegToRad(k.ddep);
  start.angles.roll_rad += DegToRad(k.droll);
  const ShorelineFitResult fit =
      FitViewToShoreline(image, start, fx.shoreline, fx.scenario.surface_up_m);
  ASSERT_TRUE(fit.accepted) << fit.reason;
  const double dep_err = RadToDeg(fit.angles.depression_rad - true_view.angles.depression_rad);
  const double roll_err = RadToDeg(fit.angles.roll_rad - true_view.angles.roll_rad);
  const double az_err = RadToDeg(fit.angles.azimuth_rad - true_view.angles.azimuth_rad);
  std::printf(
      "camera %d zoom %.2f epoch %d: %d samples, rms %.2f px; errors az %.4f dep %.4f "
      "roll %.4f deg (start %.3f %.3f %.3f), sigma dep %.4f roll %.4f\n",
      k.camera, truth.zoom, k.epoch, fit.samples, fit.rms_px, az_err, dep_err, roll_err, k.daz,
      k.ddep, k.droll, fit.sigma_deg[1], fit.sigma_deg[2]);
  // One pixel of this view in degrees: the fit must be a small fraction of it.
  const double px_deg = RadToDeg(1.0 / true_view.intrinsics.fy);
  EXPECT_LT(std::abs(dep_err), k.tolerance_px * px_deg);
  EXPECT_LT(std::abs(roll_err), 0.02);
  // Azimuth is weak on a nearly straight shore: it must not get worse than the prior allows.
  EXPECT_LT(std::abs(az_err), std::abs(k.daz) + 0.05);
}

INSTANTIATE_TEST_SUITE_P(
    Views, ShorelineFitSim,
    ::testing::Values(
        // Zoomed on the north shore (the far views the accuracy depends on), open water.
        // Measured (noise and JPEG on): 0.01-0.2 px off in depression on open water.
        Case{0, 20, 95, 0.05, 0, 0.03, 0.08, -0.05, 0.25},
        Case{1, -60, 95, 0.05, 0, -0.04, -0.07, 0.06, 0.25},
        // Wide, across the reservoir.
        Case{0, 40, 40, 0.12, 0, 0.02, -0.05, 0.04, 0.25},
        Case{1, -100, 60, 0.12, 0, 0.0, 0.06, -0.03, 0.25},
        // Snow on the ice to the shore, clear and in fog (900 m): the step is the slush margin
        // against the gravel (measured -0.0049 / -0.0068 deg, 0.35-0.5 px, in both): keyframes
        // are better taken over open water.
        Case{0, 20, 95, 0.05, 2, 0.03, 0.05, 0.03, 0.6},
        Case{1, -60, 95, 0.05, 2, -0.04, -0.05, 0.03, 0.75},
        Case{0, 20, 95, 0.05, 3, 0.03, 0.05, 0.03, 0.6},
        Case{1, -60, 95, 0.05, 3, -0.04, -0.05, 0.03, 0.75}),
    [](const ::testing::TestParamInfo<Case>& i) { return "case" + std::to_string(i.index); });

// False steps on the water side of a quarter of the samples (dark streaks 30-40 px below the
// true shore, as ripples or a wake give at a long zoom: 18 px per 0.05 deg here) with the start
// 0.05 deg off in depression: the fit must still land on the shore (it did not, 0 of 3 such
// placements accepted, before the robust start). Started from plain least squares, the
// false steps pulled the first solution between the two and the Huber cut kept 4 of 147 samples
// (reservoir-a seed 2, 2026-11-25, the far north shore at zoom 0.62; finding 36).
TEST(ShorelineFit, FalseStepsOnTheWaterSideDoNotCarryTheFit) {
  const Case k{0, 20, 95, 0.012, 0, 0.0, -0.05, 0.0, 0.5};
  const Fixture& fx = Shared();
  const auto& cam = fx.scenario.cameras.at(0);
  sim::TruePointing truth;
  const CameraView true_view = TrueView(cam, k, fx.scenario.surface_up_m, &truth);
  cv::Mat image = RenderTrueFrame(fx, cam, truth, k.epoch).clone();
  // A dark streak below the true shore in every fourth 24-px block of columns.
  int streaked = 0;
  for (int x0 = 0; x0 + 24 <= image.cols; x0 += 96) {
    // The shore row at this block: the first strong step up the column from the water.
    int shore_row = -1;
    const int x = x0 + 12;
    for (int y = image.rows - 2; y > 0 && shore_row < 0; --y) {
      const cv::Vec3b a = image.at<cv::Vec3b>(y, x), b = image.at<cv::Vec3b>(y - 1, x);
      if (cv::norm(cv::Vec3d(a[0], a[1], a[2]) - cv::Vec3d(b[0], b[1], b[2])) > 40.0) {
        shore_row = y;
      }
    }
    if (shore_row < 40) continue;
    cv::rectangle(image, cv::Rect(x0, shore_row + 30, 24, 10), cv::Scalar(40, 50, 45), cv::FILLED);
    ++streaked;
  }
  ASSERT_GT(streaked, 10);
  CameraView start = true_view;
  start.angles.depression_rad += DegToRad(k.ddep);
  const ShorelineFitResult fit =
      FitViewToShoreline(image, start, fx.shoreline, fx.scenario.surface_up_m);
  ASSERT_TRUE(fit.accepted) << fit.reason;
  const double dep_err = RadToDeg(fit.angles.depression_rad - true_view.angles.depression_rad);
  const double px_deg = RadToDeg(1.0 / true_view.intrinsics.fy);
  std::printf("false steps in %d blocks: %d samples, depression error %.2f px\n", streaked,
              fit.samples, dep_err / px_deg);
  EXPECT_LT(std::abs(dep_err), k.tolerance_px * px_deg);
}

TEST(ShorelineFit, NoShoreInTheFrameIsNotAccepted) {
  const Fixture& fx = Shared();
  const auto& cam = fx.scenario.cameras.at(0);
  sim::TruePointing truth;
  const CameraView view = TrueView(cam, Case{0, 0, 0, 0.05, 0, 0, 0, 0, 0}, 0.0, &truth);
  const cv::Mat flat(view.intrinsics.height, view.intrinsics.width, CV_8UC3,
                     cv::Scalar(150, 160, 170));
  const ShorelineFitResult fit = FitViewToShoreline(flat, view, fx.shoreline, 0.0);
  EXPECT_FALSE(fit.accepted);
  EXPECT_NE(fit.reason.find("shoreline samples"), std::string::npos) << fit.reason;
  EXPECT_DOUBLE_EQ(fit.angles.depression_rad, view.angles.depression_rad);
}

TEST(ShorelineFit, OptionsCheckNamesTheField) {
  ShorelineFitOptions o;
  o.passes = 0;
  try {
    o.Check();
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("passes"), std::string::npos);
  }
}

}  // namespace
}  // namespace icewatch::measure
