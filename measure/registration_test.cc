#include "measure/registration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace icewatch::measure {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A band-limited random texture as a sum of plane waves: an exact sub-pixel shift of it is just
// another evaluation (interpolating a sampled texture would bias the reference motion).
struct Waves {
  std::vector<double> kx, ky, phase;
  Waves(unsigned seed, double k_max, int n = 40) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < n; ++i) {
      const double k = k_max * std::sqrt(u(rng)), a = 2 * M_PI * u(rng);
      kx.push_back(k * std::cos(a));
      ky.push_back(k * std::sin(a));
      phase.push_back(2 * M_PI * u(rng));
    }
  }
  double operator()(double x, double y) const {
    double v = 0;
    for (size_t i = 0; i < kx.size(); ++i) v += std::sin(kx[i] * x + ky[i] * y + phase[i]);
    return 128 + 14 * v;
  }
};

cv::Mat ShiftedWaves(const Waves& w, cv::Size size, double dx, double dy) {
  cv::Mat1b out(size);
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) out(v, u) = cv::saturate_cast<uchar>(w(u - dx, v - dy));
  }
  return out;
}

// A camera looking at a textured sphere: the texture is a function of the ENU ray's azimuth and
// elevation, so two pointings give exactly the images a rotating camera would see.
cv::Mat RenderSphere(const Waves& w, const Pointing& p, const PinholeIntrinsics& k, cv::Size size) {
  const Eigen::Matrix3d r = EnuFromCamera(p);
  cv::Mat1b out(size);
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      const Eigen::Vector3d d = r * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const double az = std::atan2(d.x(), d.y()) / kDeg;
      const double el = std::atan2(d.z(), std::hypot(d.x(), d.y())) / kDeg;
      out(v, u) = cv::saturate_cast<uchar>(w(az, el));
    }
  }
  return out;
}

TEST(Registration, RotationConventions) {
  const Eigen::Matrix3d r = EnuFromCamera({90.0, 0.0, 0.0});
  EXPECT_NEAR(r.col(2).x(), 1.0, 1e-12);  // looking east
  const Eigen::Matrix3d d = EnuFromCamera({0.0, 10.0, 0.0});
  EXPECT_NEAR(d.col(2).z(), -std::sin(10 * kDeg), 1e-12);  // looking down
  const Eigen::Matrix3d rl = EnuFromCamera({0.0, 0.0, 5.0});
  EXPECT_LT(rl.col(0).z(), 0.0);  // positive roll: the right axis dips
  const Pointing back = PointingFromRotation(EnuFromCamera({-33.0, 4.5, 1.25}));
  EXPECT_NEAR(back.azimuth_deg, -33.0, 1e-9);
  EXPECT_NEAR(back.depression_deg, 4.5, 1e-9);
  EXPECT_NEAR(back.roll_deg, 1.25, 1e-9);
}

TEST(Registration, OptionsCheckNamesField) {
  RegistrationOptions o;
  o.finest_level = 5;
  o.pyramid_levels = 2;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

TEST(Registration, RecoversSubPixelShift) {
  const Waves waves(7, 0.5);
  const double dx = 3.3, dy = -1.7;
  const cv::Mat key = ShiftedWaves(waves, {480, 320}, 0, 0);
  const cv::Mat frame = ShiftedWaves(waves, {480, 320}, dx, dy);
  const PinholeIntrinsics k{800, 800, 239.5, 159.5};
  cv::Mat1b mask(key.size(), static_cast<uchar>(0));
  mask(cv::Rect(20, 20, 440, 120)).setTo(255);  // "land" in the upper part only
  const ImageMotion m = EstimateImageMotion(key, frame, mask, k);
  ASSERT_TRUE(m.ok) << m.failure;
  EXPECT_EQ(m.method, "ecc");
  EXPECT_NEAR(m.dx_px, dx, 0.03);
  EXPECT_NEAR(m.dy_px, dy, 0.03);
  EXPECT_NEAR(m.rotation_deg, 0.0, 0.01);
  EXPECT_GT(m.correlation, 0.95);

  // Features as the fallback: ECC is made to fail by an unreachable correlation.
  RegistrationOptions o;
  o.min_correlation = 0.99999;
  const ImageMotion f = EstimateImageMotion(key, frame, cv::Mat(), k, o);
  ASSERT_TRUE(f.ok) << f.failure;
  EXPECT_EQ(f.method, "orb");
  EXPECT_NEAR(f.dx_px, dx, 0.3);
  EXPECT_NEAR(f.dy_px, dy, 0.3);
}

// Land streaked along the image rows (fields at a grazing angle) re-taken after a pan error of
// 150 px, beyond the reach of the alignment's pyramid from no motion: it fails there, and started
// from the phase correlation's translation it finds the motion exactly.
TEST(Registration, AFarMoveIsFoundByTheTranslationSearch) {
  cv::Mat1f noise(600, 1300);
  cv::RNG rng(11);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  cv::Mat1f streaks;
  cv::GaussianBlur(noise, streaks, cv::Size(0, 0), 5.0, 0.8);
  cv::Scalar mean, dev;
  cv::meanStdDev(streaks, mean, dev);
  cv::Mat texture;
  streaks.convertTo(texture, CV_8U, 14.0 / dev[0], 128.0 - 14.0 * mean[0] / dev[0]);
  const int dx = 150, dy = 6;  // frame(u, v) = texture(u - dx, v - dy)
  const cv::Rect view(200, 100, 960, 400);
  const cv::Mat key = texture(view).clone();
  const cv::Mat frame = texture(view - cv::Point(dx, dy)).clone();
  const PinholeIntrinsics k{1600, 1600, 479.5, 199.5};
  cv::Mat1b mask(key.size(), static_cast<uchar>(0));
  mask(cv::Rect(10, 10, 940, 180)).setTo(255);
  RegistrationOptions o;
  o.feature_fallback = false;
  const ImageMotion m = EstimateImageMotion(key, frame, mask, k, o);
  ASSERT_TRUE(m.ok) << m.failure;
  EXPECT_EQ(m.method, "ecc-searched");
  EXPECT_NEAR(m.dx_px, dx, 0.05);
  EXPECT_NEAR(m.dy_px, dy, 0.05);
  o.translation_search_retry = false;
  const ImageMotion plain = EstimateImageMotion(key, frame, mask, k, o);
  EXPECT_FALSE(plain.ok && std::abs(plain.dx_px - dx) < 1.0) << plain.method << " " << plain.dx_px;
}

TEST(Registration, FogLikeContrastIsRegisteredByTheNormalisedRetry) {
  // Fog blends the land with the air light by distance: gain and bias vary across the frame.
  const Waves waves(11, 0.5);
  const double dx = -2.4, dy = 1.1;
  const cv::Size size(480, 320);
  const cv::Mat key = ShiftedWaves(waves, size, 0, 0);
  cv::Mat1b frame = ShiftedWaves(waves, size, dx, dy);
  for (int v = 0; v < frame.rows; ++v) {
    for (int u = 0; u < frame.cols; ++u) {
      const double t = 1.0 - 0.85 * u / (frame.cols - 1.0);  // transmission
      frame(v, u) = cv::saturate_cast<uchar>(t * frame(v, u) + (1.0 - t) * 235.0);
    }
  }
  const PinholeIntrinsics k{800, 800, 239.5, 159.5};
  RegistrationOptions o;
  o.feature_fallback = false;
  o.contrast_normalized_retry = false;
  const ImageMotion plain = EstimateImageMotion(key, frame, cv::Mat(), k, o);
  EXPECT_FALSE(plain.ok) << "correlation " << plain.correlation;
  o.contrast_normalized_retry = true;
  const ImageMotion m = EstimateImageMotion(key, frame, cv::Mat(), k, o);
  ASSERT_TRUE(m.ok) << m.failure;
  EXPECT_EQ(m.method, "ecc-normalized");
  EXPECT_NEAR(m.dx_px, dx, 0.05);
  EXPECT_NEAR(m.dy_px, dy, 0.05);
  EXPECT_NEAR(m.rotation_deg, 0.0, 0.01);
  // Clear weather: the first attempt succeeds, no retry.
  const ImageMotion clear =
      EstimateImageMotion(key, ShiftedWaves(waves, size, dx, dy), cv::Mat(), k, o);
  ASSERT_TRUE(clear.ok) << clear.failure;
  EXPECT_EQ(clear.method, "ecc");
}

TEST(Registration, RecoversPanTiltRollOfRotatedCamera) {
  const cv::Size size(640, 360);
  const PinholeIntrinsics k{1200, 1200, 319.5, 179.5};
  // Waves of >= 0.6 deg wavelength in azimuth/elevation: >= 12 px at this focal length.
  const Waves tex(11, 2 * M_PI / 0.6);
  // Steep and shallow depressions: the pan/roll coupling grows with depression.
  for (double dep : {3.0, 25.0}) {
    const Pointing key_true{20.0, dep, 0.3};
    const Pointing frame_true{20.0 + 0.12, dep - 0.07, 0.3 + 0.05};
    const cv::Mat key = RenderSphere(tex, key_true, k, size);
    const cv::Mat frame = RenderSphere(tex, frame_true, k, size);
    const Pointing reported{20.0, dep, 0.3};  // the head claims it did not move
    const ImageMotion m = EstimateImageMotion(key, frame, cv::Mat(), k);
    ASSERT_TRUE(m.ok) << m.failure;
    RegistrationOptions o;  // the roll step turns the content by 0.1 deg (no PTZ head does)
    o.max_image_rotation_deg = 0.2;
    const PoseCorrection c = MotionToPoseCorrection(m, k, key_true, reported, o);
    ASSERT_TRUE(c.accepted) << c.reason;
    EXPECT_NEAR(c.dpan_deg, 0.12, 0.003) << "depression " << dep;
    EXPECT_NEAR(c.dtilt_deg, -0.07, 0.003) << "depression " << dep;
    EXPECT_NEAR(c.droll_deg, 0.05, 0.003) << "depression " << dep;
    EXPECT_GT(c.quality, 0.9);
  }
}

TEST(Registration, RejectsImplausibleCorrection) {
  ImageMotion m;
  m.ok = true;
  m.correlation = 0.99;
  const PinholeIntrinsics k{1000, 1000, 320, 180};
  m.keyframe_to_frame = cv::Matx23d(1, 0, -60, 0, 1, 0);  // 60 px at f = 1000: 3.4 deg
  const PoseCorrection c = MotionToPoseCorrection(m, k, {0, 5, 0}, {0, 5, 0});
  EXPECT_FALSE(c.accepted);
  EXPECT_NE(c.reason.find("implausible"), std::string::npos);
  m.ok = false;
  m.failure = std::string(3, 'x');  // not a literal: GCC 12 -Wrestrict false positive
  EXPECT_FALSE(MotionToPoseCorrection(m, k, {0, 5, 0}, {0, 5, 0}).accepted);
}

// A head that only pans and tilts turns the content of a re-taken frame by hundredths of a
// degree; a fit that turns it by a tenth is a false match (fog), whatever its correlation.
TEST(Registration, RejectsAnImageRotationThePanTiltHeadCannotMake) {
  const PinholeIntrinsics k{1000, 1000, 320, 180};
  ImageMotion m;
  m.ok = true;
  m.correlation = 0.9;
  const double a = 0.1 * M_PI / 180.0;
  m.rotation_deg = 0.1;  // about the principal point
  m.keyframe_to_frame =
      cv::Matx23d(std::cos(a), -std::sin(a), 320 - 320 * std::cos(a) + 180 * std::sin(a),
                  std::sin(a), std::cos(a), 180 - 320 * std::sin(a) - 180 * std::cos(a));
  PoseCorrection c = MotionToPoseCorrection(m, k, {0, 5, 0}, {0, 5, 0});
  EXPECT_FALSE(c.accepted);
  EXPECT_NE(c.reason.find("implausible image rotation"), std::string::npos) << c.reason;
  RegistrationOptions loose;
  loose.max_image_rotation_deg = 0.2;
  c = MotionToPoseCorrection(m, k, {0, 5, 0}, {0, 5, 0}, loose);
  EXPECT_TRUE(c.accepted) << c.reason;
  EXPECT_NEAR(c.droll_deg, -0.1, 0.005);  // the content turns against the camera
}

TEST(Registration, KeyframeStoreRefines) {
  KeyframeStore store;
  const cv::Mat key = ShiftedWaves(Waves(3, 0.4), {300, 200}, 0, 0);
  const PinholeIntrinsics k{500, 500, 149.5, 99.5};
  EXPECT_FALSE(store.Refine("s1", "cam-a", key, {}).has_value());
  store.Set("s1", "cam-a", {key, cv::Mat(), {10, 2, 0}, k});
  const auto c = store.Refine("s1", "cam-a", key, {10, 2, 0});
  ASSERT_TRUE(c.has_value());
  EXPECT_TRUE(c->accepted) << c->reason;
  EXPECT_NEAR(c->dpan_deg, 0.0, 1e-3);
}

}  // namespace
}  // namespace icewatch::measure
