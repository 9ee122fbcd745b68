// Calibration of the simulated cameras on the shared scenario. The test is a scorer: it reads
// the scenario truth to check the solved parameters and residuals against the error model.
#include "bench/sim_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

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

// Heads bolted at any heading, tilted by a degree: the sweep finds the markers without a prior on
// the pan zero. The scenario's truth is rewritten (the measuring side never reads it).
struct MountCase {
  double pan_zero_deg[2];
  double tilt_offset_deg[2];
};

class ArbitraryPanZeroTest : public ::testing::TestWithParam<MountCase> {};

TEST_P(ArbitraryPanZeroTest, CalibratesReservoirAWithHeadsTurned) {
  const MountCase mc = GetParam();
  std::ifstream in(std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json");
  nlohmann::json j = nlohmann::json::parse(in);
  for (int i = 0; i < 2; ++i) {
    j["cameras"][i]["truth"]["pan_zero_azimuth_deg"] = mc.pan_zero_deg[i];
    j["cameras"][i]["truth"]["tilt_offset_deg"] = mc.tilt_offset_deg[i];
  }
  const sim::Scenario scenario = sim::ParseScenario(j.dump(), "reservoir-a (heads turned)");
  const SiteKnowledge site = SiteKnowledgeFromScenario(scenario);
  sim::RenderOptions ro;
  const sim::Renderer renderer(scenario, ro);
  std::vector<SimCamera> cams;
  const auto start = scenario.ice.front().from;
  for (std::size_t i = 0; i < scenario.cameras.size(); ++i) {
    cams.emplace_back(scenario.cameras[i], renderer, 300 + i, sim::PtzMechanics::Options{},
                      start);
  }
  const auto results = CalibrateSimCameras(site, cams, SimCalibrationOptions{});
  ASSERT_EQ(results.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& truth = scenario.cameras[i].truth;
    const auto& ptz = scenario.cameras[i].ptz;
    const auto& r = results[i];
    const auto& c = r.calibration;
    SCOPED_TRACE(r.camera_id);
    std::printf("%s: pan zero %.4f (truth %.4f) +- %.4f, tilt offset %.4f (truth %.4f) +- %.4f, "
                "sweep %d of %zu frames, coarse %.3f/%.3f from %d GCPs, rms %.2f px %.3f m\n",
                r.camera_id.c_str(), c.mount.pan_zero_azimuth_deg, truth.pan_zero_azimuth_deg,
                c.StdError("pan_zero_azimuth_deg"), c.mount.tilt_offset_deg, truth.tilt_offset_deg,
                c.StdError("tilt_offset_deg"), r.sweep_frames, r.sweep.poses.size(),
                r.coarse.mount.pan_zero_azimuth_deg, r.coarse.mount.tilt_offset_deg, r.coarse.gcps,
                c.rms_px, c.rms_m);
    EXPECT_TRUE(c.converged);
    EXPECT_GE(r.coarse.gcps, 2);
    EXPECT_LE(r.sweep_frames, static_cast<int>(r.sweep.poses.size()));
    // The coarse mount is good enough to aim a zoomed-in pass.
    EXPECT_NEAR(std::remainder(r.coarse.mount.pan_zero_azimuth_deg - truth.pan_zero_azimuth_deg,
                               360.0), 0.0, 1.0);
    EXPECT_NEAR(r.coarse.mount.tilt_offset_deg, truth.tilt_offset_deg, 1.0);
    // The aimed passes find every marker but gcp-7's (its board is edge-on to both cameras in
    // the fine passes) in most of their frames.
    std::map<std::string, int> seen;
    for (const auto& o : r.observations) ++seen[o.gcp_id];
    for (const auto& g : site.gcps) {
      if (g.id == "gcp-7") continue;
      EXPECT_GE(seen[g.id], 7) << g.id;
    }
    for (const auto& id : r.gcps_never_seen) EXPECT_EQ(id, "gcp-7");
    const double se_pan = c.StdError("pan_zero_azimuth_deg");
    const double se_tilt = c.StdError("tilt_offset_deg");
    ASSERT_GT(se_pan, 0.0);
    ASSERT_GT(se_tilt, 0.0);
    EXPECT_NEAR(std::remainder(c.mount.pan_zero_azimuth_deg - truth.pan_zero_azimuth_deg, 360.0),
                0.0, 3.0 * se_pan);
    EXPECT_NEAR(c.mount.tilt_offset_deg, truth.tilt_offset_deg, 3.0 * se_tilt);
    const double sigma_deg =
        std::sqrt(ptz.repeatability_deg * ptz.repeatability_deg +
                  0.25 * ptz.backlash_deg * ptz.backlash_deg +
                  0.5 * scenario.cameras[i].wind.jitter_deg * scenario.cameras[i].wind.jitter_deg);
    double sum2 = 0.0;
    for (const auto& res : c.residuals) sum2 += std::pow(res.residual_m / res.range_m, 2);
    const double rms_angle_deg = std::sqrt(sum2 / c.residuals.size()) * 180.0 / M_PI;
    EXPECT_LT(rms_angle_deg, 1.5 * std::sqrt(2.0) * sigma_deg);
  }
}

INSTANTIATE_TEST_SUITE_P(Heads, ArbitraryPanZeroTest,
                         ::testing::Values(MountCase{{10.0, 348.0}, {1.2, -1.2}},
                                           MountCase{{95.0, 262.0}, {-1.2, 1.2}},
                                           MountCase{{200.0, 17.0}, {1.2, 1.2}}));

}  // namespace
}  // namespace icewatch::bench
