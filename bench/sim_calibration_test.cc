// Calibration of the simulated cameras on the shared scenario. The test is a scorer: it reads
// the scenario truth to check the solved parameters and residuals against the error model.
#include "bench/sim_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include <cstdlib>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sim/site_generator.h"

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


// Generated sites (issue 19's imperfect survey: the lens's k1 off its datasheet by up to 0.02,
// 2 cm RTK error on the GCPs, the zoom reported to 0.001): the survey's solution is within 3
// standard errors of the truth, k1 included. The same observations solved with the priors off
// (k1, GCP positions and reported zoom exact: the solver before finding 32) are printed
// alongside. Seeds: ICEWATCH_SURVEY_SEEDS (comma separated; default 303, not tuned on: see
// bench/ACCURACY_NOTES.md finding 32). About 2-4 minutes per site.
std::vector<unsigned> SurveySeeds() {
  const char* env = std::getenv("ICEWATCH_SURVEY_SEEDS");
  std::vector<unsigned> seeds;
  std::stringstream in(env != nullptr && *env != 0 ? env : "303");
  for (std::string item; std::getline(in, item, ',');) seeds.push_back(std::stoul(item));
  return seeds;
}

TEST(GeneratedSiteCalibrationTest, SolvedOffsetsWithinThreeStandardErrors) {
  for (const unsigned seed : SurveySeeds()) {
    const sim::Scenario scenario =
        sim::ParseScenario(sim::GenerateSite(seed).dump(), "generated-" + std::to_string(seed));
    const SiteKnowledge site = SiteKnowledgeFromScenario(scenario);
    sim::RenderOptions ro;
    ro.truth_mask = false;
    ro.noise_seed = 1;
    const sim::Renderer renderer(scenario, ro);
    std::vector<SimCamera> cams;
    for (std::size_t i = 0; i < scenario.cameras.size(); ++i) {
      // As bench accuracy with --seed 1.
      cams.emplace_back(scenario.cameras[i], renderer,
                        7919u + static_cast<unsigned>(i) * 104729u + 1u,
                        sim::PtzMechanics::Options{}, scenario.ice.front().from);
    }
    const SimCalibrationOptions options;
    const auto results = CalibrateSimCameras(site, cams, options);
    ASSERT_EQ(results.size(), scenario.cameras.size());
    for (std::size_t i = 0; i < results.size(); ++i) {
      const sim::ScenarioCamera& cam = scenario.cameras[i];
      const measure::CameraCalibration& c = results[i].calibration;
      SCOPED_TRACE("seed " + std::to_string(seed) + " " + cam.id);
      // The old solver on the same observations.
      measure::CalibrationOptions off = options.solver;
      off.k1_prior_sigma = 0.0;
      off.gcp_horizontal_sigma_m = 0.0;
      off.gcp_vertical_sigma_m = 0.0;
      off.zoom_report_sigma = 0.0;
      off.initial_mount = c.mount;
      off.initial_from_data = false;
      const measure::CameraCalibration old = measure::CalibrateCamera(
          site.cameras[i].center_in_enu, site.cameras[i].lens, results[i].observations, off);
      auto z = [&](const measure::CameraCalibration& k, const std::string& name, double truth,
                   bool angle) {
        double v = std::numeric_limits<double>::quiet_NaN();
        for (std::size_t p = 0; p < k.parameter_names.size(); ++p) {
          if (k.parameter_names[p] == name) v = k.values[p];
        }
        const double d = angle ? std::remainder(v - truth, 360.0) : v - truth;
        return d / k.StdError(name);
      };
      const sim::CameraTruth& t = cam.truth;
      std::vector<std::pair<std::string, double>> truths = {
          {"pan_zero_azimuth_deg", t.pan_zero_azimuth_deg},
          {"tilt_offset_deg", t.tilt_offset_deg},
          {"roll_deg", t.roll_deg}};
      for (const auto& name : c.parameter_names) {
        if (name.rfind("focal_scale@", 0) == 0) truths.emplace_back(name, t.focal_scale);
      }
      // k1 is solved only where the frames determine it (CalibrationOptions.k1_max_se_share);
      // else the datasheet's is kept and said so, and the other parameters must still hold.
      if (c.k1_status == "solved") {
        truths.emplace_back("k1_offset", t.k1_offset);
      } else {
        EXPECT_EQ(c.k1_offset, 0.0);
        EXPECT_NE(c.k1_status.find("not determined by the frames"), std::string::npos)
            << c.k1_status;
      }
      double gcp_err2 = 0.0, gcp_left2 = 0.0;
      const std::size_t n_gcps = c.gcp_corrections.size();
      for (const auto& g : c.gcp_corrections) {
        for (const auto& sg : scenario.gcps) {
          if (sg.id != g.gcp_id) continue;
          gcp_err2 += (sg.enu - sg.truth_enu).squaredNorm();
          gcp_left2 += (sg.enu + g.correction_enu_m - sg.truth_enu).squaredNorm();
        }
      }
      std::printf("seed %u %s: k1_offset truth %+.4f solved %+.4f +- %.4f (%s); focal truth %.5f; "
                  "GCP error RMS %.3f m -> %.3f m after correction; rms %.2f px sigma0 %.2f\n",
                  seed, cam.id.c_str(), t.k1_offset, c.k1_offset, c.StdError("k1_offset"),
                  c.k1_status.c_str(),
                  t.focal_scale, std::sqrt(gcp_err2 / std::max<std::size_t>(1, n_gcps)),
                  std::sqrt(gcp_left2 / std::max<std::size_t>(1, n_gcps)),
                  c.rms_px, c.sigma0);
      for (const auto& [name, truth] : truths) {
        const bool angle = name == "pan_zero_azimuth_deg";
        const double z_new = z(c, name, truth, angle);
        const double z_old = name == "k1_offset" ? std::numeric_limits<double>::quiet_NaN()
                                                 : z(old, name, truth, angle);
        std::printf("  %-24s z before %+6.2f after %+6.2f (se before %.5f after %.5f)\n",
                    name.c_str(), z_old, z_new, old.StdError(name), c.StdError(name));
        EXPECT_LE(std::abs(z_new), 3.0) << name;
      }
    }
  }
}

}  // namespace
}  // namespace icewatch::bench
