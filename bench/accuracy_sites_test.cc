#include "bench/accuracy_sites.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "tests/command_testing.h"

namespace icewatch::bench {
namespace {

// --- the CLI's options ---

using CliResult = icewatch::testing::CommandResult;

CliResult RunIcewatch(const std::string& args) {
  return icewatch::testing::RunCommand(std::string(ICEWATCH_BIN_DIR) +
                                       "/icewatch bench accuracy " + args + " 2>&1");
}

TEST(AccuracySitesCliTest, BadOptionsExitTwoNamingTheOption) {
  const std::string scenario = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";
  const struct {
    std::string args;
    std::string names;
  } cases[] = {
      {"--sites 0 --first-seed 1", "--sites"},
      {"--sites 1001 --first-seed 1", "--sites"},
      {"--sites x --first-seed 1", "--sites"},
      {"--sites 2", "--first-seed"},
      {"--sites 2 --first-seed -1", "--first-seed"},
      {"--sites 2 --first-seed 4294967295", "--first-seed"},
      {"--sites 2 --first-seed 1 --jobs 0", "--jobs"},
      {"--sites 2 --first-seed 1 --seed -3", "--seed"},
      {"--sites 2 --first-seed 1 --scenario " + scenario, "--scenario"},
      {"--sites 2 --first-seed 1 --seeds 1,2", "--seeds"},
      {"--sites 2 --first-seed 1 --diagnostics /tmp/x", "--diagnostics"},
      {"--sites 2 --first-seed 1 --method fast", "--method"},
      {"--scenario " + scenario + " --first-seed 3", "--first-seed"},
      {"--sites 2 --first-seed 1 --json /nonexistent-dir/out.json", "--json"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const CliResult r = RunIcewatch(c.args);
    EXPECT_NE(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(c.names), std::string::npos) << r.output;
  }
  // Usage errors are exit 2; an unwritable --json is a run error (not 0 either, checked above).
  EXPECT_EQ(RunIcewatch("--sites 0 --first-seed 1").exit_code, 2);
  EXPECT_EQ(RunIcewatch("--sites 2").exit_code, 2);
}

TEST(AccuracySitesOptionsTest, CheckNamesTheField) {
  auto message = [](const SitesOptions& o) {
    try {
      o.Check();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  SitesOptions o;
  EXPECT_EQ(message(o), "no error");
  o.sites = 0;
  EXPECT_NE(message(o).find("SitesOptions.sites"), std::string::npos) << message(o);
  o = {};
  o.jobs = 65;
  EXPECT_NE(message(o).find("SitesOptions.jobs"), std::string::npos) << message(o);
  o = {};
  o.first_seed = 4294967295u;
  o.sites = 2;
  EXPECT_NE(message(o).find("SitesOptions.first_seed"), std::string::npos) << message(o);
  o = {};
  o.residual_factor = 0.0;
  EXPECT_NE(message(o).find("SitesOptions.residual_factor"), std::string::npos) << message(o);
  o = {};
  o.edge_share_target = 1.5;
  EXPECT_NE(message(o).find("SitesOptions.edge_share_target"), std::string::npos) << message(o);
  o = {};
  o.accuracy.verbose = true;
  EXPECT_NE(message(o).find("SitesOptions.accuracy"), std::string::npos) << message(o);
  o = {};
  o.generator.min_across_m = 10.0;
  EXPECT_NE(message(o).find("min_across_m"), std::string::npos) << message(o);
  o = {};
  o.accuracy.gsd_m = 0.0;
  EXPECT_NE(message(o).find("gsd_m"), std::string::npos) << message(o);
}

// --- the per-site figures and the summary on hand-made results ---

FrameScore Epoch(double err_m2, double rmse_m, double limit_m, int samples) {
  FrameScore f;
  f.from = "2026-12-01T00:00:00Z";
  f.area_abs_error_m2 = err_m2;
  f.edge_rmse_m = rmse_m;
  f.edge_ptz_limit_m = limit_m;
  f.edge_samples = samples;
  return f;
}

// A measured site of a 1000 m2 reservoir (area errors in m2 are tenths of a percent x 10).
SiteResult Measured(unsigned seed, std::vector<FrameScore> frames, bool commissioning_ok) {
  SiteResult s;
  s.seed = seed;
  s.status = SiteStatus::kMeasured;
  s.reservoir_area_m2 = 1000.0;
  s.frames = std::move(frames);
  CameraCommissioning c;
  c.id = "cam-a";
  c.residual_ok = true;
  c.offsets_ok = commissioning_ok;
  s.cameras = {c, c};
  s.cameras[1].id = "cam-b";
  ScoreSite(&s);
  return s;
}

TEST(AccuracySitesSummaryTest, PerSiteMediansComeFromTheEpochsWithAnEdge) {
  // Epochs: no edge (open water), then RMSEs 0.2, 0.6, 0.3 m against limits 0.5, 0.3, 0.4 m.
  const SiteResult s = Measured(7,
                                {Epoch(0.5, 0.0, 0.0, 0), Epoch(1.0, 0.2, 0.5, 100),
                                 Epoch(4.0, 0.6, 0.3, 50), Epoch(2.0, 0.3, 0.4, 80)},
                                true);
  EXPECT_DOUBLE_EQ(s.max_area_error_pct, 0.4);
  EXPECT_TRUE(s.edge_scored);
  EXPECT_DOUBLE_EQ(s.median_edge_rmse_m, 0.3);
  EXPECT_DOUBLE_EQ(s.median_edge_ptz_limit_m, 0.4);
  EXPECT_TRUE(s.edge_ok);
  EXPECT_TRUE(s.commissioning_ok);
  // Even count: the mean of the two middle values; 0.45 > 0.4 fails the edge target.
  const SiteResult t = Measured(8, {Epoch(1.0, 0.3, 0.5, 10), Epoch(1.0, 0.6, 0.3, 10)}, false);
  EXPECT_DOUBLE_EQ(t.median_edge_rmse_m, 0.45);
  EXPECT_DOUBLE_EQ(t.median_edge_ptz_limit_m, 0.4);
  EXPECT_FALSE(t.edge_ok);
  EXPECT_FALSE(t.commissioning_ok);
  const SiteResult none = Measured(9, {Epoch(0.1, 0.0, 0.0, 0)}, true);
  EXPECT_FALSE(none.edge_scored);
  EXPECT_FALSE(none.edge_ok);
}

TEST(AccuracySitesSummaryTest, WorstMedianAndSharesOverSites) {
  SitesOptions options;
  std::vector<SiteResult> sites;
  // Site 1: 0.1 / 0.25 %, edge ok, commissioning on target.
  sites.push_back(Measured(1, {Epoch(1.0, 0.2, 0.3, 10), Epoch(2.5, 0.2, 0.3, 10)}, true));
  // Site 2: 0.5 % (over) / 0.05 %, edge over, offsets off target.
  sites.push_back(Measured(2, {Epoch(5.0, 0.9, 0.3, 10), Epoch(0.5, 0.9, 0.3, 10)}, false));
  // Site 3: commissioning failed.
  SiteResult failed;
  failed.seed = 3;
  failed.status = SiteStatus::kCommissioningFailed;
  failed.failure = "calibration of camera cam-b: only 2 of 6 GCP markers found";
  ScoreSite(&failed);
  sites.push_back(failed);
  // Site 4: measured, no scored edge (open water and full cover only), 0.2 %.
  sites.push_back(Measured(4, {Epoch(2.0, 0.0, 0.0, 0)}, true));
  // Site 5: edge ok, 0.3 % exactly (meets the target).
  sites.push_back(Measured(5, {Epoch(3.0, 0.1, 0.2, 10)}, true));

  const SitesSummary s = SummarizeSites(sites, options);
  EXPECT_EQ(s.sites, 5);
  EXPECT_EQ(s.measured, 4);
  EXPECT_EQ(s.commissioned, 4);
  EXPECT_EQ(s.commissioning_on_target, 3);
  EXPECT_DOUBLE_EQ(s.commissioned_share, 0.8);
  EXPECT_DOUBLE_EQ(s.commissioning_on_target_share, 0.6);
  EXPECT_FALSE(s.commissioning_target_met);
  EXPECT_EQ(s.epochs, 6);
  EXPECT_EQ(s.epochs_area_ok, 5);
  EXPECT_DOUBLE_EQ(s.worst_area_error_pct, 0.5);
  EXPECT_EQ(s.worst_area_seed, 2u);
  // Epoch errors 0.1 0.25 0.5 0.05 0.2 0.3: median (0.2 + 0.25) / 2.
  EXPECT_NEAR(s.median_area_error_pct, 0.225, 1e-12);
  EXPECT_FALSE(s.area_target_met);
  EXPECT_EQ(s.edge_sites, 3);
  EXPECT_EQ(s.edge_ok_sites, 2);
  // The failed site counts against the edge share; the site without an edge does not count.
  EXPECT_DOUBLE_EQ(s.edge_ok_share, 0.5);
  EXPECT_FALSE(s.edge_target_met);

  // Only sites 1 and 5: every target met.
  const SitesSummary good = SummarizeSites({sites[0], sites[4]}, options);
  EXPECT_TRUE(good.area_target_met);
  EXPECT_TRUE(good.edge_target_met);
  EXPECT_TRUE(good.commissioning_target_met);
  EXPECT_DOUBLE_EQ(good.worst_area_error_pct, 0.3);
  EXPECT_EQ(good.worst_area_seed, 5u);

  const nlohmann::json j = SitesJson(sites, options);
  ASSERT_EQ(j["results"].size(), 5u);
  EXPECT_EQ(j["results"][2]["status"], "commissioning failed");
  EXPECT_EQ(j["results"][2]["failure"], failed.failure);
  EXPECT_DOUBLE_EQ(j["summary"]["edge_ok_share"].get<double>(), 0.5);
  EXPECT_EQ(j["summary"]["worst_area_seed"], 2);
  const std::string table = SitesSummaryTable(sites, options);
  EXPECT_NE(table.find("only 2 of 6 GCP markers"), std::string::npos) << table;
  EXPECT_NE(table.find("NOT met"), std::string::npos) << table;
}

// --- the commissioning check against the truth fields ---

TEST(AccuracySitesCommissioningTest, ResidualAndOffsetsAgainstTheTruth) {
  sim::Scenario scenario;
  sim::ScenarioCamera cam;
  cam.id = "cam-a";
  cam.ptz.repeatability_deg = 0.04;
  cam.ptz.backlash_deg = 0.0;
  cam.wind.jitter_deg = 0.0;
  cam.truth.pan_zero_azimuth_deg = 0.01;
  cam.truth.tilt_offset_deg = 1.0;
  cam.truth.roll_deg = 0.2;
  cam.truth.focal_scale = 1.02;
  scenario.cameras = {cam};

  SimCameraCalibration cal;
  cal.camera_id = "cam-a";
  auto& c = cal.calibration;
  c.mount.pan_zero_azimuth_deg = 359.99;  // 0.02 deg from the truth across north: z 2
  c.mount.tilt_offset_deg = 1.05;         // z 5: off
  c.mount.roll_deg = 0.2;
  c.parameter_names = {"pan_zero_azimuth_deg",  "tilt_offset_deg",        "roll_deg",
                       "principal_offset_x_px", "focal_scale@zoom=0.000", "focal_scale@zoom=0.500"};
  c.values = {359.99, 1.05, 0.2, 3.0, 1.021, 1.05};
  c.std_errors = {0.01, 0.01, 0.05, 1.0, 0.002, 0.01};
  // Residuals of 0.05 deg per axis: sqrt(2) x 0.05 deg as a 2D angle at 100 m.
  for (int i = 0; i < 4; ++i) {
    measure::CalibrationResidual r;
    r.range_m = 100.0;
    r.residual_m = 100.0 * std::sqrt(2.0) * 0.05 * M_PI / 180.0;
    c.residuals.push_back(r);
  }
  SitesOptions options;
  const std::vector<CameraCommissioning> out = CheckCommissioning(scenario, {cal}, options);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].pointing_noise_deg, 0.04, 1e-12);
  EXPECT_NEAR(out[0].residual_rms_deg, 0.05, 1e-9);
  EXPECT_TRUE(out[0].residual_ok);          // 0.05 <= 1.5 x 0.04
  ASSERT_EQ(out[0].parameters.size(), 5u);  // pan, tilt, roll, two focal groups
  EXPECT_NEAR(out[0].parameters[0].z, 2.0, 1e-6);
  EXPECT_TRUE(out[0].parameters[0].ok);
  EXPECT_NEAR(out[0].parameters[1].z, 5.0, 1e-6);
  EXPECT_FALSE(out[0].parameters[1].ok);
  EXPECT_TRUE(out[0].parameters[2].ok);
  EXPECT_EQ(out[0].parameters[3].name, "focal_scale@zoom=0.000");
  EXPECT_TRUE(out[0].parameters[3].ok);   // z 0.5
  EXPECT_FALSE(out[0].parameters[4].ok);  // z 3
  EXPECT_FALSE(out[0].offsets_ok);

  options.residual_factor = 1.2;  // 0.05 > 1.2 x 0.04
  EXPECT_FALSE(CheckCommissioning(scenario, {cal}, options)[0].residual_ok);
  EXPECT_THROW(CheckCommissioning(scenario, {}, options), std::invalid_argument);
}

// --- end to end: a failed site is reported and the run goes on ---

// Three small sites, one epoch each, the cheap configuration of accuracy_test: the first cannot
// be generated, the second keeps two GCPs (the survey needs three), the third is measured.
TEST(AccuracySitesRunTest, FailedSitesAreReportedAndTheRunGoesOn) {
  SitesOptions options;
  options.first_seed = 11;
  options.sites = 3;
  options.jobs = 2;
  options.generator.min_across_m = 150.0;
  options.generator.max_across_m = 160.0;
  options.accuracy.method = measure::PipelineMethod::kStereo;
  options.accuracy.max_epochs = 1;
  options.accuracy.gsd_m = 0.08;
  options.accuracy.shore_radial_gsd_m = 0.0;
  options.accuracy.calibration.frame_offsets = {{0, 0}, {0.6, 0.5}, {-0.6, -0.5}};
  options.accuracy.calibration.pair_frames = 0;
  const SiteSource source = [&](unsigned seed) {
    if (seed == 11) throw std::runtime_error("no site for seed 11");
    nlohmann::json site = sim::GenerateSite(seed, options.generator);
    if (seed == 12) site["gcps"].erase(site["gcps"].begin() + 2, site["gcps"].end());
    return site;
  };
  std::vector<unsigned> done;
  const std::vector<SiteResult> r =
      RunSites(options, source, [&](const SiteResult& s) { done.push_back(s.seed); });
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(done.size(), 3u);
  EXPECT_EQ(r[0].seed, 11u);
  EXPECT_EQ(r[0].status, SiteStatus::kFailed);
  EXPECT_NE(r[0].failure.find("no site for seed 11"), std::string::npos) << r[0].failure;
  EXPECT_EQ(r[1].seed, 12u);
  EXPECT_EQ(r[1].status, SiteStatus::kCommissioningFailed) << r[1].failure;
  EXPECT_NE(r[1].failure.find("calibration of camera"), std::string::npos) << r[1].failure;
  EXPECT_EQ(r[1].geometry.gcps, 2);
  EXPECT_EQ(r[2].seed, 13u);
  ASSERT_EQ(r[2].status, SiteStatus::kMeasured) << r[2].failure;
  ASSERT_EQ(r[2].frames.size(), 1u);
  EXPECT_GT(r[2].frames[0].coverage, 0.5);
  ASSERT_EQ(r[2].cameras.size(), 2u);
  for (const auto& c : r[2].cameras) {
    EXPECT_GT(c.observations, 3);
    EXPECT_GT(c.pointing_noise_deg, 0.0);
    EXPECT_GE(c.parameters.size(), 4u);  // pan, tilt, roll and at least one focal scale
  }
  EXPECT_GT(r[2].geometry.across_m, 140.0);
  EXPECT_EQ(r[2].geometry.heights_m.size(), 2u);
  const SitesSummary s = SummarizeSites(r, options);
  EXPECT_EQ(s.measured, 1);
  EXPECT_EQ(s.commissioned, 1);
  EXPECT_EQ(s.epochs, 1);
}

}  // namespace
}  // namespace icewatch::bench
