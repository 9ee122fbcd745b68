#include "measure/calibration.h"

#include <cmath>
#include <limits>
#include <algorithm>
#include <map>
#include <random>

#include <gtest/gtest.h>

namespace icewatch::measure {
namespace {

LensDatasheet TestLens() {
  LensDatasheet lens;
  lens.zoom_curve_mm = {{0.0, 4.8}, {0.25, 21.0}, {0.5, 45.0}, {1.0, 120.0}};
  lens.k1 = {{0.0, -0.28}, {0.25, -0.05}, {1.0, 0.0}};
  lens.k2 = {{0.0, 0.07}, {1.0, 0.0}};
  return lens;
}

// Observations of GCPs rendered with a known calibration and Gaussian pixel noise, each GCP
// seen at several places in the frame (the focal scale needs off-centre views).
std::vector<GcpObservation> Synthesize(const Eigen::Vector3d& center, const LensDatasheet& lens,
                                       const CameraCalibration& truth, double noise_px,
                                       unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  const std::vector<Eigen::Vector3d> gcps = {
      {-160, 60, 0.6}, {-150, 180, 0.5}, {-30, 230, 0.8}, {90, 220, 0.7}, {160, 150, 0.6}};
  std::vector<GcpObservation> obs;
  for (std::size_t i = 0; i < gcps.size(); ++i) {
    for (double zoom : {0.3, 0.5}) {
      const AimResult aim =
          AimAtGroundPoint(center, truth.mount, lens, truth.LensAt(zoom), gcps[i], 1.0);
      // Offsets as fractions of the half field of view.
      const Intrinsics k = IntrinsicsAtZoom(lens, truth.LensAt(zoom), zoom);
      const double half_h = RadToDeg(std::atan(0.5 * k.width / k.fx));
      const double half_v = RadToDeg(std::atan(0.5 * k.height / k.fy));
      for (const auto& off : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.7, 0.6),
                              Eigen::Vector2d(-0.7, -0.5), Eigen::Vector2d(0.6, -0.6),
                              Eigen::Vector2d(-0.6, 0.6)}) {
        GcpObservation o;
        o.gcp_id = "g" + std::to_string(i);
        o.gcp_in_enu = gcps[i];
        o.zoom = zoom;
        o.pan_deg = aim.pan_deg + off.x() * half_h;
        o.tilt_deg = aim.tilt_deg + off.y() * half_v;
        const Projection pr = PredictPixel(center, lens, truth, o.pan_deg, o.tilt_deg, zoom,
                                           gcps[i]);
        if (!pr.ok()) continue;
        o.pixel = pr.pixel + Eigen::Vector2d(noise(rng), noise(rng));
        obs.push_back(o);
      }
    }
  }
  return obs;
}

TEST(CalibrationTest, RecoversKnownParametersWithinTheirStandardErrors) {
  const LensDatasheet lens = TestLens();
  const Eigen::Vector3d center(0, 0, 9.0);
  CameraCalibration truth;
  truth.mount = {3.0, 0.15, 0.05};
  truth.principal_offset_px = Eigen::Vector2d(3.2, -2.1);
  truth.focal_scale_by_zoom = {{0.3, 1.012}, {0.5, 1.012}};
  const auto obs = Synthesize(center, lens, truth, 0.5, 7);
  ASSERT_GE(obs.size(), 30u);
  CalibrationOptions options;
  options.pixel_sigma_px = 0.5;
  const CameraCalibration c = CalibrateCamera(center, lens, obs, options);
  EXPECT_TRUE(c.converged);
  EXPECT_NEAR(c.sigma0, 1.0, 0.35);
  EXPECT_NEAR(c.rms_px, 0.5 * std::sqrt(2.0), 0.3);
  auto within = [&](const std::string& name, double value, double truth_value) {
    const double se = c.StdError(name);
    ASSERT_TRUE(std::isfinite(se)) << name;
    EXPECT_LT(std::abs(value - truth_value), 4.0 * se + 1e-9) << name << " se " << se;
  };
  within("pan_zero_azimuth_deg", c.mount.pan_zero_azimuth_deg, 3.0);
  within("tilt_offset_deg", c.mount.tilt_offset_deg, 0.15);
  within("roll_deg", c.mount.roll_deg, 0.05);
  EXPECT_NEAR(c.mount.pan_zero_azimuth_deg, 3.0, 0.01);
  EXPECT_NEAR(c.mount.roll_deg, 0.05, 0.02);
  ASSERT_EQ(c.focal_scale_by_zoom.size(), 2u);
  EXPECT_NEAR(c.focal_scale_by_zoom[0].second, 1.012, 0.002);
  EXPECT_NEAR(c.focal_scale_by_zoom[1].second, 1.012, 0.002);
  // Once solved, predictions land on the noiseless pixels.
  const auto clean = Synthesize(center, lens, truth, 0.0, 7);
  for (const auto& o : clean) {
    const Projection pr = PredictPixel(center, lens, c, o.pan_deg, o.tilt_deg, o.zoom,
                                       o.gcp_in_enu);
    EXPECT_LT((pr.pixel - o.pixel).norm(), 1.0);
  }
}

// Frames that each show two markers 5 deg apart, the head off by 0.05 deg (1 sigma) on every
// move: the pair's separation measures the focal scale, which one marker per frame cannot.
TEST(CalibrationTest, MarkersSeenTogetherMeasureTheFocalScaleDespitePointingNoise) {
  const LensDatasheet lens = TestLens();
  const Eigen::Vector3d center(0, 0, 9.0);
  CameraCalibration truth;
  truth.mount = {3.0, 0.15, 0.05};
  truth.principal_offset_px = Eigen::Vector2d(3.2, -2.1);
  truth.focal_scale_by_zoom = {{0.3, 1.012}};
  std::vector<Eigen::Vector3d> gcps;
  for (int i = 0; i < 15; ++i) {
    const double az = DegToRad(-35.0 + 5.0 * i);
    gcps.emplace_back(200.0 * std::sin(az), 200.0 * std::cos(az), 0.5);
  }
  std::mt19937 rng(11);
  std::normal_distribution<double> pointing(0.0, 0.05), detection(0.0, 0.3);
  std::vector<GcpObservation> obs;
  for (int f = 0; f + 1 < static_cast<int>(gcps.size()); ++f) {
    const Eigen::Vector3d mid = 0.5 * (gcps[f] + gcps[f + 1]);
    const AimResult aim = AimAtGroundPoint(center, truth.mount, lens, truth.LensAt(0.3), mid, 1.0);
    const double e_pan = pointing(rng), e_tilt = pointing(rng);
    for (int g : {f, f + 1}) {
      GcpObservation o;
      o.gcp_id = std::to_string(g);  // not "g" + ...: GCC 12 -Wrestrict false positive
      o.gcp_in_enu = gcps[g];
      o.zoom = 0.3;
      o.pan_deg = aim.pan_deg;  // reported: the commanded pose
      o.tilt_deg = aim.tilt_deg;
      o.frame = f;
      const Projection pr = PredictPixel(center, lens, truth, aim.pan_deg + e_pan,
                                         aim.tilt_deg + e_tilt, 0.3, gcps[g]);
      ASSERT_TRUE(pr.ok());
      o.pixel = pr.pixel + Eigen::Vector2d(detection(rng), detection(rng));
      obs.push_back(o);
    }
  }
  // And each marker alone, off-centre (as a calibration also shoots them): its place in the frame
  // moves with the pointing error, which a model without per-frame pointing reads as scale.
  const Intrinsics k = IntrinsicsAtZoom(lens, truth.LensAt(0.3), 0.3);
  const double half_h = RadToDeg(std::atan(0.5 * k.width / k.fx));
  int frame = 100;
  for (std::size_t g = 0; g < gcps.size(); ++g) {
    const AimResult aim =
        AimAtGroundPoint(center, truth.mount, lens, truth.LensAt(0.3), gcps[g], 1.0);
    for (double off : {-0.6, 0.6}) {
      GcpObservation o;
      o.gcp_id = std::to_string(g);
      o.gcp_in_enu = gcps[g];
      o.zoom = 0.3;
      o.pan_deg = aim.pan_deg - off * half_h;
      o.tilt_deg = aim.tilt_deg;
      o.frame = frame++;
      const Projection pr = PredictPixel(center, lens, truth, o.pan_deg + pointing(rng),
                                         o.tilt_deg + pointing(rng), 0.3, gcps[g]);
      ASSERT_TRUE(pr.ok());
      o.pixel = pr.pixel + Eigen::Vector2d(detection(rng), detection(rng));
      obs.push_back(o);
    }
  }
  CalibrationOptions options;
  options.frame_pointing_sigma_deg = 0.05;
  options.pixel_sigma_px = 0.3;
  const CameraCalibration c = CalibrateCamera(center, lens, obs, options);
  ASSERT_EQ(c.focal_scale_by_zoom.size(), 1u);
  EXPECT_NEAR(c.focal_scale_by_zoom[0].second, 1.012, 0.001);
  EXPECT_NEAR(c.sigma0, 1.0, 0.4);
  // The reported residuals keep the head's pointing error (0.05 deg is ~8 px at this zoom).
  EXPECT_GT(c.rms_px, 3.0);
  // pan, tilt, roll, principal x/y, focal scale: the per-frame pointing and the GCP positions
  // are not reported in the table, and k1 (markers within 0.6 of the half width at zoom 0.3)
  // is not determined by these frames, so the datasheet's is kept.
  EXPECT_EQ(c.parameter_names.size(), 6u);
  EXPECT_NE(c.k1_status.find("not determined"), std::string::npos) << c.k1_status;

  // The same frames with the pointing error left in the pixel noise: the scale is off by more.
  CalibrationOptions old_model;
  old_model.pixel_sigma_px = 2.0;
  const CameraCalibration o = CalibrateCamera(center, lens, obs, old_model);
  EXPECT_GT(std::abs(o.focal_scale_by_zoom[0].second - 1.012),
            2.0 * std::abs(c.focal_scale_by_zoom[0].second - 1.012));
}

TEST(CalibrationTest, StartsFromUnknownPanZero) {
  const LensDatasheet lens = TestLens();
  const Eigen::Vector3d center(10, -20, 8.0);
  CameraCalibration truth;
  truth.mount = {357.5, -0.2, -0.1};
  truth.focal_scale_by_zoom = {{0.3, 0.991}};
  const auto obs = Synthesize(center, lens, truth, 0.3, 3);
  CalibrationOptions options;  // initial mount 0: 2.5 deg off
  const CameraCalibration c = CalibrateCamera(center, lens, obs, options);
  EXPECT_NEAR(std::remainder(c.mount.pan_zero_azimuth_deg - 357.5, 360.0), 0.0, 0.01);
  EXPECT_NEAR(c.mount.tilt_offset_deg, -0.2, 0.02);
  EXPECT_LT(c.rms_px, 1.0);
}

TEST(CalibrationTest, RejectsTooFewObservationsAndBadZoom) {
  const LensDatasheet lens = TestLens();
  std::vector<GcpObservation> obs(2);
  EXPECT_THROW(CalibrateCamera(Eigen::Vector3d(0, 0, 8), lens, obs), std::invalid_argument);
  obs.resize(5);
  obs[3].zoom = 1.5;
  try {
    CalibrateCamera(Eigen::Vector3d(0, 0, 8), lens, obs);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("zoom"), std::string::npos);
  }
}

TEST(CalibrationTest, JsonRoundTripAndErrorsNameThePath) {
  CameraCalibration c;
  c.mount = {3.0, 0.1, 0.02};
  c.principal_offset_px = Eigen::Vector2d(1, 2);
  c.focal_scale_by_zoom = {{0.2, 1.01}, {0.6, 1.02}};
  const CameraCalibration back = CalibrationFromJson(CalibrationToJson(c), "cal");
  EXPECT_DOUBLE_EQ(back.mount.pan_zero_azimuth_deg, 3.0);
  EXPECT_DOUBLE_EQ(back.LensAt(0.4).focal_scale, 1.015);
  nlohmann::json j = CalibrationToJson(c);
  j["roll_deg"] = "x";
  try {
    CalibrationFromJson(j, "cameras[1]");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cameras[1].roll_deg"), std::string::npos);
  }
}


// A lens 0.015 off its datasheet k1 and GCPs surveyed with 2 cm RTK error, seen at wide zooms at
// several distances from the frame centre (k1 moves a pixel by k1 r^3, the focal scale by
// (s - 1) r: only different radii tell them apart), each frame with its own pointing error.
struct WideSurvey {
  LensDatasheet lens = TestLens();
  Eigen::Vector3d center = Eigen::Vector3d(0, 0, 9.0);
  CameraCalibration truth;
  std::vector<GcpObservation> obs;
  std::vector<Eigen::Vector3d> true_gcps;
};

// zoom_step > 0: the head reports its zoom rounded to this step (the true zoom of each GCP's
// look is drawn off the grid), as real heads and icewatch-camsim do.
WideSurvey MakeWideSurvey(unsigned seed, double zoom_step = 0.0) {
  WideSurvey s;
  s.truth.mount = {41.0, 0.4, 0.12};
  s.truth.principal_offset_px = Eigen::Vector2d(2.5, -1.5);
  s.truth.focal_scale_by_zoom = {{0.0, 1.011}, {0.1, 1.011}};
  s.truth.k1_offset = 0.015;
  std::mt19937 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const std::vector<Eigen::Vector3d> gcps = {{-70, 40, 0.6}, {-50, 90, 0.5}, {-10, 120, 0.8},
                                             {35, 100, 0.7}, {80, 60, 0.6},  {20, 45, 0.4}};
  int frame = 0;
  for (std::size_t i = 0; i < gcps.size(); ++i) {
    s.true_gcps.push_back(gcps[i]);
    const Eigen::Vector3d surveyed =
        gcps[i] + Eigen::Vector3d(0.014 * unit(rng), 0.014 * unit(rng), 0.02 * unit(rng));
    for (double reported_zoom : {0.0, 0.1}) {
      double zoom = reported_zoom;
      if (zoom_step > 0.0) {
        zoom = reported_zoom + zoom_step * std::uniform_real_distribution<double>(0.0, 0.5)(rng);
      }
      const AimResult aim =
          AimAtGroundPoint(s.center, s.truth.mount, s.lens, s.truth.LensAt(zoom), gcps[i], 1.0);
      const Intrinsics k = IntrinsicsAtZoom(s.lens, s.truth.LensAt(zoom), zoom);
      const double half_h = RadToDeg(std::atan(0.5 * k.width / k.fx));
      const double half_v = RadToDeg(std::atan(0.5 * k.height / k.fy));
      for (double f : {0.0, 0.3, 0.6, 0.85}) {
        for (const auto& dir : {Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1),
                                Eigen::Vector2d(1, -1), Eigen::Vector2d(-1, -1)}) {
          if (f == 0.0 && dir != Eigen::Vector2d(1, 1)) continue;
          GcpObservation o;
          o.gcp_id = std::string("g") + std::to_string(i);
          o.gcp_in_enu = surveyed;
          o.zoom = reported_zoom;
          o.pan_deg = aim.pan_deg + f * dir.x() * half_h;
          o.tilt_deg = aim.tilt_deg + 0.8 * f * dir.y() * half_v;
          o.frame = frame++;
          const Projection pr =
              PredictPixel(s.center, s.lens, s.truth, o.pan_deg + 0.05 * unit(rng),
                           o.tilt_deg + 0.05 * unit(rng), zoom, gcps[i]);
          if (!pr.ok()) continue;
          o.pixel = pr.pixel + 0.3 * Eigen::Vector2d(unit(rng), unit(rng));
          s.obs.push_back(o);
        }
      }
    }
  }
  return s;
}

CalibrationOptions WideSurveyOptions() {
  CalibrationOptions o;
  o.frame_pointing_sigma_deg = 0.05;
  o.pixel_sigma_px = 0.3;
  o.zoom_group_tolerance = 0.02;
  // These frames report their true zoom (ZoomReportedToAStepIsAParameter rounds it): the
  // default prior on the zoom would only widen the focal scale's errors (rms z 0.2-0.4).
  o.zoom_report_sigma = 0.0;
  return o;
}

double Z(const CameraCalibration& c, const std::string& name, double truth) {
  for (std::size_t p = 0; p < c.parameter_names.size(); ++p) {
    if (c.parameter_names[p] == name) {
      const double d = name == "pan_zero_azimuth_deg" ? std::remainder(c.values[p] - truth, 360.0)
                                                      : c.values[p] - truth;
      return d / c.std_errors[p];
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// Over 20 draws of the noise and the survey errors: with k1 and the GCP positions solved the
// z = (solved - truth) / SE of every parameter has an RMS near 1 (40 draws while writing the
// test: 0.95-1.27); with them fixed (the old solver) the unmodelled k1 pulls the widest focal
// scale off by ~11 SE on every draw, as on the generated sites of finding 29.
TEST(CalibrationTest, SolvesTheLensK1AndTheGcpPositionsWithHonestErrors) {
  const std::vector<std::pair<std::string, double>> truths = {
      {"pan_zero_azimuth_deg", 41.0},  {"tilt_offset_deg", 0.4},
      {"roll_deg", 0.12},              {"principal_offset_x_px", 2.5},
      {"principal_offset_y_px", -1.5}, {"focal_scale@zoom=0.000", 1.011},
      {"focal_scale@zoom=0.100", 1.011}, {"k1_offset", 0.015}};
  std::map<std::string, double> sum_z2, beyond3;
  double old_focal_abs_z = 0.0;
  int k1_within_1se = 0, gcp_improved = 0;
  const int draws = 20;
  CalibrationOptions off = WideSurveyOptions();
  off.k1_prior_sigma = 0.0;
  off.gcp_horizontal_sigma_m = off.gcp_vertical_sigma_m = 0.0;
  off.zoom_report_sigma = 0.0;
  for (int seed = 1; seed <= draws; ++seed) {
    SCOPED_TRACE(seed);
    const WideSurvey s = MakeWideSurvey(seed);
    ASSERT_GE(s.obs.size(), 100u);
    const CameraCalibration c = CalibrateCamera(s.center, s.lens, s.obs, WideSurveyOptions());
    EXPECT_TRUE(c.converged);
    const double se_k1 = c.StdError("k1_offset");
    ASSERT_TRUE(std::isfinite(se_k1));
    // Measured well inside its prior (0.02): the data, not the prior, decide it.
    EXPECT_LT(se_k1, 0.004);
    k1_within_1se += std::abs(c.k1_offset - 0.015) <= se_k1 ? 1 : 0;
    for (const auto& [name, truth] : truths) {
      const double z = Z(c, name, truth);
      ASSERT_TRUE(std::isfinite(z)) << name;
      sum_z2[name] += z * z;
      beyond3[name] += std::abs(z) > 3.0 ? 1 : 0;
    }
    // One correction per GCP, standard errors on every axis within the prior; the corrected
    // positions are closer to the truth than the surveyed ones.
    ASSERT_EQ(c.gcp_corrections.size(), s.true_gcps.size());
    double before2 = 0.0, after2 = 0.0;
    for (std::size_t g = 0; g < c.gcp_corrections.size(); ++g) {
      const GcpCorrection& gc = c.gcp_corrections[g];
      ASSERT_EQ(gc.gcp_id, std::string("g") + std::to_string(g));
      EXPECT_GT(gc.std_error_m.minCoeff(), 0.0) << gc.gcp_id;
      EXPECT_LE(gc.std_error_m.maxCoeff(), 0.02 + 1e-9) << gc.gcp_id;
      const Eigen::Vector3d surveyed =
          std::find_if(s.obs.begin(), s.obs.end(), [&](const GcpObservation& o) {
            return o.gcp_id == gc.gcp_id;
          })->gcp_in_enu;
      before2 += (surveyed - s.true_gcps[g]).squaredNorm();
      after2 += (surveyed + gc.correction_enu_m - s.true_gcps[g]).squaredNorm();
    }
    gcp_improved += after2 < before2 ? 1 : 0;
    const CameraCalibration old = CalibrateCamera(s.center, s.lens, s.obs, off);
    old_focal_abs_z += std::abs(Z(old, "focal_scale@zoom=0.000", 1.011)) / draws;
  }
  for (const auto& [name, truth] : truths) {
    const double rms = std::sqrt(sum_z2[name] / draws);
    std::printf("%-24s rms z %.2f, beyond 3: %.0f of %d\n", name.c_str(), rms, beyond3[name],
                draws);
    EXPECT_GT(rms, 0.5) << name;  // not inflated
    EXPECT_LT(rms, 1.6) << name;  // not overconfident
    EXPECT_LE(beyond3[name], 1) << name;
  }
  std::printf("k1 within 1 se in %d of %d; GCPs closer to the truth in %d; old solver's "
              "focal_scale@zoom=0 mean |z| %.1f\n",
              k1_within_1se, draws, gcp_improved, old_focal_abs_z);
  EXPECT_GE(k1_within_1se, draws / 2);  // 68 % expected
  EXPECT_GE(gcp_improved, draws * 3 / 4);
  EXPECT_GT(old_focal_abs_z, 5.0);
}

// The reported zoom rounded to 0.001: each GCP's looks share a zoom up to 0.0005 off the reported
// one, a focal error of up to 0.4 % at zoom 0.1. With a correction per reported zoom (prior
// 0.0003) the focal scale stays within its errors; with the reported zoom taken as exact it
// does not.
TEST(CalibrationTest, ZoomReportedToAStepIsAParameter) {
  double sum_z2 = 0.0, sum_z2_exact = 0.0;
  const int draws = 8;
  for (int seed = 1; seed <= draws; ++seed) {
    const WideSurvey s = MakeWideSurvey(seed, 0.001);
    CalibrationOptions o = WideSurveyOptions();
    o.zoom_report_sigma = CalibrationOptions().zoom_report_sigma;  // 0.0003: a 0.001 step
    const CameraCalibration c = CalibrateCamera(s.center, s.lens, s.obs, o);
    o.zoom_report_sigma = 0.0;
    const CameraCalibration e = CalibrateCamera(s.center, s.lens, s.obs, o);
    for (const char* name : {"focal_scale@zoom=0.000", "focal_scale@zoom=0.100"}) {
      sum_z2 += std::pow(Z(c, name, 1.011), 2) / (2 * draws);
      sum_z2_exact += std::pow(Z(e, name, 1.011), 2) / (2 * draws);
    }
  }
  std::printf("focal rms z: zoom solved %.2f, reported zoom exact %.2f\n", std::sqrt(sum_z2),
              std::sqrt(sum_z2_exact));
  EXPECT_LT(std::sqrt(sum_z2), 1.6);
  EXPECT_GT(std::sqrt(sum_z2_exact), 2.0);
}

TEST(CalibrationTest, WithThePriorsOffTheDatasheetK1AndSurveyedGcpsAreFixed) {
  const WideSurvey s = MakeWideSurvey(1);
  CalibrationOptions off = WideSurveyOptions();
  off.k1_prior_sigma = 0.0;
  off.gcp_horizontal_sigma_m = 0.0;
  off.gcp_vertical_sigma_m = 0.0;
  off.zoom_report_sigma = 0.0;
  const CameraCalibration c = CalibrateCamera(s.center, s.lens, s.obs, off);
  EXPECT_EQ(c.k1_offset, 0.0);
  EXPECT_TRUE(std::isnan(c.StdError("k1_offset")));
  EXPECT_TRUE(c.gcp_corrections.empty());
  EXPECT_EQ(c.parameter_names.size(), 7u);  // pan, tilt, roll, cx, cy, two focal scales
  // The unmodelled k1 (0.015) pulls the focal scale off by many of its standard errors, as on
  // the generated sites of finding 29.
  const double z0 = Z(c, "focal_scale@zoom=0.000", 1.011);
  const double z1 = Z(c, "focal_scale@zoom=0.100", 1.011);
  EXPECT_GT(std::max(std::abs(z0), std::abs(z1)), 3.0) << z0 << " " << z1;
  // Only the horizontal GCP axes solved: the up corrections stay 0 with no standard error.
  CalibrationOptions horizontal = WideSurveyOptions();
  horizontal.gcp_vertical_sigma_m = 0.0;
  const CameraCalibration h = CalibrateCamera(s.center, s.lens, s.obs, horizontal);
  ASSERT_EQ(h.gcp_corrections.size(), 6u);
  for (const auto& g : h.gcp_corrections) {
    EXPECT_EQ(g.correction_enu_m.z(), 0.0);
    EXPECT_EQ(g.std_error_m.z(), 0.0);
    EXPECT_GT(g.std_error_m.x(), 0.0);
  }
}

// Markers seen only near the frame centre at a long zoom: k1 r^3 is too small there to tell k1
// from the focal scale, so the solved offset would be the prior's and the focal scale's trade
// and is dropped for the datasheet k1; the same lens seen off-centre at wide zooms keeps it.
TEST(CalibrationTest, K1IsKeptOnlyWhereTheFramesDetermineIt) {
  const WideSurvey s = MakeWideSurvey(3);
  std::vector<GcpObservation> narrow;
  for (GcpObservation o : s.obs) {
    o.zoom = 0.3;  // reported and true zoom (the pixel is re-predicted below)
    const AimResult aim =
        AimAtGroundPoint(s.center, s.truth.mount, s.lens, s.truth.LensAt(o.zoom),
                         o.gcp_in_enu, 1.0);
    o.pan_deg = aim.pan_deg + 0.2 * (narrow.size() % 3 == 0 ? 1.0 : -1.0);
    o.tilt_deg = aim.tilt_deg + 0.1 * (narrow.size() % 2 == 0 ? 1.0 : -1.0);
    const Projection pr =
        PredictPixel(s.center, s.lens, s.truth, o.pan_deg, o.tilt_deg, o.zoom, o.gcp_in_enu);
    if (!pr.ok()) continue;
    o.pixel = pr.pixel + 0.3 * Eigen::Vector2d(std::cos(7.0 * narrow.size()),
                                               std::sin(11.0 * narrow.size()));
    narrow.push_back(o);
  }
  ASSERT_GT(narrow.size(), 20u);
  const CalibrationOptions o = WideSurveyOptions();
  const CameraCalibration weak = CalibrateCamera(s.center, s.lens, narrow, o);
  EXPECT_EQ(weak.k1_offset, 0.0);
  EXPECT_NE(weak.k1_status.find("not determined by the frames"), std::string::npos)
      << weak.k1_status;
  EXPECT_TRUE(std::isnan(weak.StdError("k1_offset")));
  EXPECT_EQ(CalibrationFromJson(CalibrationToJson(weak), "cal").k1_status, weak.k1_status);
  // With a share of 1 the prior-dominated offset is kept (the solver's raw answer).
  CalibrationOptions keep = o;
  keep.k1_max_se_share = 1.0;
  const CameraCalibration raw = CalibrateCamera(s.center, s.lens, narrow, keep);
  EXPECT_EQ(raw.k1_status, "solved");
  EXPECT_GT(raw.StdError("k1_offset") / raw.sigma0, o.k1_max_se_share * o.k1_prior_sigma);
  // The wide survey determines it.
  const CameraCalibration wide = CalibrateCamera(s.center, s.lens, s.obs, o);
  EXPECT_EQ(wide.k1_status, "solved");
  EXPECT_NEAR(wide.k1_offset, 0.015, 4.0 * wide.StdError("k1_offset"));
}

TEST(CalibrationTest, ViewFromCalibrationAppliesTheSolvedK1) {
  const LensDatasheet lens = TestLens();
  CameraCalibration c;
  c.focal_scale_by_zoom = {{0.0, 1.0}};
  const CameraView v0 = ViewFromCalibration(Eigen::Vector3d::Zero(), lens, c, 0, 0, 0.0);
  c.k1_offset = 0.02;
  const CameraView v1 = ViewFromCalibration(Eigen::Vector3d::Zero(), lens, c, 0, 0, 0.0);
  EXPECT_DOUBLE_EQ(v1.intrinsics.k1, v0.intrinsics.k1 + 0.02);
}

TEST(CalibrationTest, OptionsCheckNamesTheField) {
  auto message = [](const CalibrationOptions& o) {
    try {
      o.Check();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CalibrationOptions o;
  o.k1_prior_sigma = -0.01;
  EXPECT_NE(message(o).find("CalibrationOptions.k1_prior_sigma"), std::string::npos);
  o = CalibrationOptions();
  o.k1_max_se_share = 0.0;
  EXPECT_NE(message(o).find("CalibrationOptions.k1_max_se_share"), std::string::npos);
  o = CalibrationOptions();
  o.gcp_horizontal_sigma_m = 2.0;
  EXPECT_NE(message(o).find("CalibrationOptions.gcp_horizontal_sigma_m"), std::string::npos);
  o = CalibrationOptions();
  o.gcp_vertical_sigma_m = std::nan("");
  EXPECT_NE(message(o).find("CalibrationOptions.gcp_vertical_sigma_m"), std::string::npos);
  o = CalibrationOptions();
  o.zoom_report_sigma = 0.1;
  EXPECT_NE(message(o).find("CalibrationOptions.zoom_report_sigma"), std::string::npos);
  EXPECT_EQ(message(CalibrationOptions()), "");
}

TEST(CalibrationTest, RejectsOneGcpAtTwoPositions) {
  WideSurvey s = MakeWideSurvey(1);
  s.obs[3].gcp_in_enu.x() += 0.5;
  try {
    CalibrateCamera(s.center, s.lens, s.obs, WideSurveyOptions());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("GCP g0"), std::string::npos) << e.what();
  }
  // With the positions fixed each observation keeps its own (the old behaviour).
  CalibrationOptions fixed = WideSurveyOptions();
  fixed.gcp_horizontal_sigma_m = fixed.gcp_vertical_sigma_m = 0.0;
  EXPECT_NO_THROW(CalibrateCamera(s.center, s.lens, s.obs, fixed));
}

TEST(CalibrationTest, K1OffsetInTheCalibrationFileIsOptional) {
  CameraCalibration c;
  c.focal_scale_by_zoom = {{0.2, 1.01}};
  c.k1_offset = -0.0123;
  c.gcp_corrections.push_back({"gcp-1", Eigen::Vector3d(0.01, -0.02, 0.03),
                               Eigen::Vector3d(0.01, 0.01, 0.02)});
  nlohmann::json j = CalibrationToJson(c);
  EXPECT_EQ(j["gcp_corrections"][0]["gcp"], "gcp-1");
  EXPECT_DOUBLE_EQ(CalibrationFromJson(j, "cal").k1_offset, -0.0123);
  j.erase("k1_offset");  // a file written before the field
  EXPECT_EQ(CalibrationFromJson(j, "cal").k1_offset, 0.0);
  j["k1_offset"] = "x";
  try {
    CalibrationFromJson(j, "cameras.cam-a");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.cam-a.k1_offset"), std::string::npos);
  }
}

}  // namespace
}  // namespace icewatch::measure
