// Calibration of the simulated cameras on the shared scenario. The test is a scorer: it reads
// the scenario truth to check the solved parameters and residuals against the error model.
#include "bench/sim_calibration.h"

#include <gtest/gtest.h>

#include <cmath>

namespace icewatch::bench {
namespace {

TEST(SimCalibrationTest, RecoversMountAndLensOfReservoirA) {
  const sim::Scenario scenario =
      sim::LoadScenario(std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json");
  const SiteKnowledge site = SiteKnowledgeFromScenario(scenario);
  sim::RenderOptions ro;
  const sim::Renderer renderer(scenario, ro);
  std::vector<SimCamera> cams;
  const auto start = scenario.ice.empty() ? sim::Clock::time_point{} : scenario.ice.front().from;
  for (std::size_t i = 0; i < scenario.cameras.size(); ++i) {
    cams.emplace_back(scenario.cameras[i], renderer, 100 + i, sim::PtzMechanics::Options{},
                      start);
  }
  SimCalibrationOptions options;
  const auto results = CalibrateSimCameras(site, cams, options);
  ASSERT_EQ(results.size(), scenario.cameras.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& truth = scenario.cameras[i].truth;
    const auto& ptz = scenario.cameras[i].ptz;
    const auto& c = results[i].calibration;
    SCOPED_TRACE(results[i].camera_id);
    EXPECT_LE(results[i].missed, results[i].frames / 5);
    EXPECT_TRUE(c.converged);
    // gcp-6 and gcp-7 stand one above the other in cam-west's view: the pair pass shoots them
    // together (gcp-7's board is edge-on to cam-east, which has no such pair).
    if (results[i].camera_id == "cam-west") {
      EXPECT_GE(results[i].pair_frames_used, 1);
      EXPECT_EQ(FramesWithSeveralMarkers(results[i].observations), results[i].pair_frames_used);
    }
    // Per-axis pointing noise of one frame (per-move error, half the backlash, wind sway).
    const double sigma_deg =
        std::sqrt(ptz.repeatability_deg * ptz.repeatability_deg +
                  0.25 * ptz.backlash_deg * ptz.backlash_deg +
                  0.5 * scenario.cameras[i].wind.jitter_deg * scenario.cameras[i].wind.jitter_deg);
    const double n = static_cast<double>(c.residuals.size());
    // The mount offsets average the per-frame noise over all observations.
    const double mean_tol = std::max(4.0 * sigma_deg / std::sqrt(n), 0.01);
    EXPECT_NEAR(std::remainder(c.mount.pan_zero_azimuth_deg - truth.pan_zero_azimuth_deg, 360.0),
                0.0, mean_tol + 4.0 * c.StdError("principal_offset_x_px") / 3000.0 * 57.3);
    EXPECT_NEAR(c.mount.tilt_offset_deg, truth.tilt_offset_deg,
                mean_tol + 4.0 * c.StdError("principal_offset_y_px") / 3000.0 * 57.3);
    EXPECT_NEAR(c.mount.roll_deg, truth.roll_deg, std::max(4.0 * c.StdError("roll_deg"), 0.05));
    for (std::size_t p = 0; p < c.parameter_names.size(); ++p) {
      std::printf("%s %-28s %12.5f +- %.5f\n", results[i].camera_id.c_str(),
                  c.parameter_names[p].c_str(), c.values[p], c.std_errors[p]);
      if (c.parameter_names[p].rfind("focal_scale", 0) == 0) {
        EXPECT_NEAR(c.values[p], truth.focal_scale, 4.0 * c.std_errors[p] + 0.001)
            << c.parameter_names[p];
        EXPECT_LT(c.std_errors[p], 0.01) << c.parameter_names[p];
      }
    }
    // Residuals: the angle they subtend is the pointing noise of one frame.
    double sum2 = 0.0;
    for (const auto& r : c.residuals) sum2 += std::pow(r.residual_m / r.range_m, 2);
    const double rms_angle_deg = std::sqrt(sum2 / n) * 180.0 / M_PI;
    const double expected = std::sqrt(2.0) * sigma_deg;
    EXPECT_GT(rms_angle_deg, 0.5 * expected);
    EXPECT_LT(rms_angle_deg, 1.5 * expected);
  }
}

}  // namespace
}  // namespace icewatch::bench
