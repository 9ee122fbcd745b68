#include "measure/mono_ranging.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace icewatch::measure {
namespace {

SeedRangingInput AxisInput(double height_m, double depression_deg) {
  SeedRangingInput in;
  in.height_m = height_m;
  in.depression_rad = DegToRad(depression_deg);
  in.fx = in.fy = 2000.0;
  in.cx = in.u = 959.5;
  in.cy = in.v = 539.5;
  return in;
}

TEST(MonoRanging, StudyFigures) {
  MonoRange r = SeedMonoRange(AxisInput(8.24, 1.679));
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.ground_distance_m, 281.11, 0.01);
  EXPECT_NEAR(r.lateral_m, 0.0, 1e-12);
  r = SeedMonoRange(AxisInput(8.24, 2.749));
  EXPECT_NEAR(r.ground_distance_m, 171.61, 0.01);
  // The study's printed 2.679 deg gives 176.10 m (DESIGN.md section 3).
  r = SeedMonoRange(AxisInput(8.24, 2.679));
  EXPECT_NEAR(r.ground_distance_m, 176.10, 0.01);
}

TEST(MonoRanging, HorizonIsNotARange) {
  SeedRangingInput in = AxisInput(8.24, 0.5);
  in.v = in.cy + 2000.0 * std::tan(DegToRad(0.5));  // ray exactly at the horizon
  EXPECT_FALSE(SeedMonoRange(in).ok);
  in.v += 10;  // above it
  const MonoRange r = SeedMonoRange(in);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(std::string(r.failure).find("horizon"), std::string::npos);
  in = AxisInput(0.0, 3.0);
  EXPECT_FALSE(SeedMonoRange(in).ok);
}

// The seed formulas measure v upwards (v - v0 > 0 above the centre, the study's convention):
// with no distortion and roll they agree with the exact ray model at image row cy - (v - v0).
TEST(MonoRanging, SeedAgreesWithExactModelWithoutRollOrDistortion) {
  CameraView view;
  view.center_in_enu = {0, 0, 12.0};
  view.angles = {DegToRad(40.0), DegToRad(6.0), 0.0};
  view.intrinsics.width = 1920;
  view.intrinsics.height = 1080;
  view.intrinsics.fx = view.intrinsics.fy = 3000.0;
  view.intrinsics.cx = 959.5;
  view.intrinsics.cy = 539.5;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> uu(0, 1919), uv(0, 1079);
  int n = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d px(uu(rng), uv(rng));
    const MonoRange exact = ExactMonoRange(view, px, 0.0);
    SeedRangingInput in;
    in.height_m = 12.0;
    in.depression_rad = view.angles.depression_rad;
    in.fx = in.fy = 3000.0;
    in.cx = 959.5;
    in.cy = 539.5;
    in.u = px.x();
    in.v = in.cy - (px.y() - in.cy);
    const MonoRange seed = SeedMonoRange(in);
    ASSERT_EQ(seed.ok, exact.ok);
    if (!exact.ok) continue;
    ++n;
    EXPECT_NEAR(seed.ground_distance_m, exact.ground_distance_m, 1e-6 * exact.ground_distance_m);
    EXPECT_NEAR(seed.lateral_m, exact.lateral_m, 1e-6 * (1 + std::abs(exact.lateral_m)));
  }
  EXPECT_GT(n, 150);
}

TEST(MonoRanging, ExactModelFeelsRoll) {
  CameraView view;
  view.center_in_enu = {0, 0, 10.0};
  view.angles = {0.0, DegToRad(3.0), DegToRad(0.5)};
  view.intrinsics.width = 1920;
  view.intrinsics.height = 1080;
  view.intrinsics.fx = view.intrinsics.fy = 3000.0;
  view.intrinsics.cx = 959.5;
  view.intrinsics.cy = 539.5;
  // Roll > 0 dips the right side: a pixel right of centre on the centre row looks lower (nearer).
  const MonoRange right = ExactMonoRange(view, {1800, 539.5}, 0.0);
  const MonoRange left = ExactMonoRange(view, {119, 539.5}, 0.0);
  ASSERT_TRUE(right.ok && left.ok);
  EXPECT_LT(right.ground_distance_m, left.ground_distance_m - 1.0);
}

TEST(MonoRanging, RangeSigma) {
  // DESIGN.md: H = 10 m, Y = 300 m: 15.7 m per 0.1 deg.
  EXPECT_NEAR(MonoRangeSigma(300.0, 10.0, DegToRad(0.1)), 15.7, 0.05);
}

}  // namespace
}  // namespace icewatch::measure
