#include "measure/calibration.h"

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
  EXPECT_EQ(c.parameter_names.size(), 6u);  // the per-frame pointing is not reported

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

}  // namespace
}  // namespace icewatch::measure
