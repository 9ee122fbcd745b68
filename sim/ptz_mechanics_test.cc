#include "sim/ptz_mechanics.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace icewatch::sim {
namespace {

using std::chrono::milliseconds;

ScenarioCamera TestCamera() {
  ScenarioCamera c;
  c.id = "test";
  c.ptz.pan_speed_dps = 120.0;
  c.ptz.tilt_speed_dps = 60.0;
  c.ptz.zoom_full_range_s = 4.0;
  c.ptz.settle_s = 0.6;
  c.ptz.repeatability_deg = 0.05;
  c.ptz.backlash_deg = 0.04;
  c.ptz.report_resolution_deg = 0.01;
  c.ptz.tilt_min_deg = -5.0;
  c.ptz.tilt_max_deg = 90.0;
  c.wind.jitter_deg = 0.015;
  c.wind.period_s = 1.8;
  return c;
}

const Clock::time_point kT0 = ParseIsoTime("2026-12-21T10:00:00Z");

Clock::time_point At(double seconds) {
  return kT0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

PtzMechanics::Options Only(bool error, bool backlash, bool wind) {
  PtzMechanics::Options o;
  o.pointing_error = error;
  o.backlash = backlash;
  o.wind = wind;
  return o;
}

TEST(PtzMechanicsTest, MoveTakesTheSlowestAxisThenSettles) {
  PtzMechanics head(TestCamera(), 1, Only(false, false, false), kT0);
  EXPECT_FALSE(head.StateAt(kT0).moving);
  // pan 60 deg at 120 dps = 0.5 s, tilt 10 deg at 60 dps = 0.17 s, zoom 0.5 x 4 s = 2 s.
  const PtzPose target{60.0, 10.0, 0.5};
  EXPECT_NEAR(head.MoveDurationS(PtzPose{}, target), 2.0, 1e-12);
  head.Command(target, kT0);
  const PtzState early = head.StateAt(At(0.25));
  EXPECT_TRUE(early.moving);
  EXPECT_NEAR(early.nominal.pan_deg, 30.0, 1e-6);   // pan at its own speed
  EXPECT_NEAR(early.nominal.tilt_deg, 10.0, 1e-6);  // tilt already there
  EXPECT_NEAR(early.nominal.zoom, 0.0625, 1e-6);
  EXPECT_NEAR(head.StateAt(At(0.6)).nominal.pan_deg, 60.0, 1e-9);
  EXPECT_TRUE(head.StateAt(At(1.99)).moving);
  EXPECT_TRUE(head.StateAt(At(1.99)).in_motion);
  EXPECT_TRUE(head.StateAt(At(2.55)).moving);  // arrived at 2.0, settling until 2.6
  EXPECT_FALSE(head.StateAt(At(2.05)).in_motion);
  const PtzState idle = head.StateAt(At(2.65));
  EXPECT_FALSE(idle.moving);
  EXPECT_NEAR(idle.reported.pan_deg, 60.0, 1e-9);
  EXPECT_NEAR(idle.reported.zoom, 0.5, 1e-9);
  EXPECT_EQ(idle.move_index, 1u);
}

TEST(PtzMechanicsTest, SpeedScalesTheDuration) {
  PtzMechanics head(TestCamera(), 1, Only(false, false, false), kT0);
  head.Command({60.0, 0.0, 0.0}, kT0, 0.5);  // 1 s instead of 0.5 s
  EXPECT_NEAR(head.StateAt(At(0.5)).nominal.pan_deg, 30.0, 1e-6);
  EXPECT_TRUE(head.StateAt(At(1.55)).moving);
  EXPECT_FALSE(head.StateAt(At(1.65)).moving);
}

TEST(PtzMechanicsTest, ReportsQuantisedAndClamped) {
  PtzMechanics head(TestCamera(), 1, Only(true, true, true), kT0);
  head.Command({12.3456, 95.0, 1.7}, kT0);
  const PtzState s = head.StateAt(At(30.0));
  EXPECT_FALSE(s.moving);
  EXPECT_NEAR(s.reported.pan_deg, 12.35, 1e-9);
  EXPECT_NEAR(s.reported.tilt_deg, 90.0, 1e-9);  // clamped to the tilt range
  EXPECT_NEAR(s.reported.zoom, 1.0, 1e-9);
  EXPECT_NEAR(s.commanded.pan_deg, 12.3456, 1e-12);
  // Quantised while moving too.
  head.Command({-30.0, 0.0, 0.0}, At(30.0));
  const PtzState m = head.StateAt(At(30.1));
  EXPECT_TRUE(m.moving);
  EXPECT_NEAR(m.reported.pan_deg / 0.01, std::round(m.reported.pan_deg / 0.01), 1e-6);
  EXPECT_LT(m.reported.pan_deg, 12.35);
  EXPECT_GT(m.reported.pan_deg, -30.0);
  // Pan wraps the short way: 170 -> -170 passes through 180.
  head.Command({170.0, 0.0, 0.0}, At(40.0));
  head.Command({-170.0, 0.0, 0.0}, At(50.0));
  EXPECT_NEAR(std::abs(head.StateAt(At(50.0 + 10.0 / 120.0)).nominal.pan_deg), 180.0, 1e-6);
}

TEST(PtzMechanicsTest, PointingErrorStatisticsMatchRepeatability) {
  PtzMechanics head(TestCamera(), 7, Only(true, false, false), kT0);
  std::vector<double> pan, tilt;
  for (int i = 0; i < 4000; ++i) {
    head.Command({(i % 2) ? 20.0 : -20.0, 5.0, 0.0}, At(i * 2.0));
    const PtzState s = head.StateAt(At(i * 2.0 + 1.5));
    EXPECT_FALSE(s.moving);
    pan.push_back(s.error.pan_deg);
    tilt.push_back(s.error.tilt_deg);
    // The error is the difference between the true and the nominal pose.
    EXPECT_NEAR(s.true_pose.pan_deg - s.nominal.pan_deg, s.error.pan_deg, 1e-9);
  }
  auto stats = [](const std::vector<double>& v, double* mean, double* sd) {
    double s = 0, s2 = 0;
    for (double x : v) s += x;
    *mean = s / v.size();
    for (double x : v) s2 += (x - *mean) * (x - *mean);
    *sd = std::sqrt(s2 / (v.size() - 1));
  };
  double mean, sd;
  stats(pan, &mean, &sd);
  EXPECT_NEAR(sd, 0.05, 0.004);
  EXPECT_NEAR(mean, 0.0, 0.004);
  stats(tilt, &mean, &sd);
  EXPECT_NEAR(sd, 0.05, 0.004);
  EXPECT_NEAR(mean, 0.0, 0.004);
}

TEST(PtzMechanicsTest, ErrorIsFixedWithinAMoveAndReproducible) {
  PtzMechanics a(TestCamera(), 3, Only(true, true, false), kT0);
  PtzMechanics b(TestCamera(), 3, Only(true, true, false), kT0);
  PtzMechanics c(TestCamera(), 4, Only(true, true, false), kT0);
  for (auto* h : {&a, &b, &c}) h->Command({10.0, 3.0, 0.2}, kT0);
  const PtzState sa = a.StateAt(At(5.0));
  EXPECT_DOUBLE_EQ(sa.error.pan_deg, a.StateAt(At(50.0)).error.pan_deg);
  EXPECT_DOUBLE_EQ(sa.error.pan_deg, b.StateAt(At(5.0)).error.pan_deg);
  EXPECT_DOUBLE_EQ(sa.error.tilt_deg, b.StateAt(At(5.0)).error.tilt_deg);
  EXPECT_NE(sa.error.pan_deg, c.StateAt(At(5.0)).error.pan_deg);
}

TEST(PtzMechanicsTest, BacklashDependsOnTheDirectionOfApproach) {
  PtzMechanics head(TestCamera(), 1, Only(false, true, false), kT0);
  head.Command({-10.0, 0.0, 0.0}, kT0);
  head.Command({10.0, 5.0, 0.0}, At(5.0));  // approach from below on both axes
  const PtzState up = head.StateAt(At(10.0));
  head.Command({30.0, 10.0, 0.0}, At(10.0));
  head.Command({10.0, 5.0, 0.0}, At(15.0));  // same target from above
  const PtzState down = head.StateAt(At(20.0));
  EXPECT_NEAR(up.error.pan_deg, 0.02, 1e-12);
  EXPECT_NEAR(down.error.pan_deg, -0.02, 1e-12);
  EXPECT_NEAR(up.true_pose.pan_deg - down.true_pose.pan_deg, 0.04, 1e-9);
  EXPECT_NEAR(up.error.tilt_deg - down.error.tilt_deg, 0.04, 1e-12);
  EXPECT_NEAR(up.reported.pan_deg, down.reported.pan_deg, 1e-12);  // the report cannot tell
}

TEST(PtzMechanicsTest, WindIsSmoothAndBoundedByJitter) {
  PtzMechanics head(TestCamera(), 5, Only(false, false, true), kT0);
  double max_abs = 0.0, prev = head.StateAt(kT0).error.pan_deg, max_step = 0.0;
  for (int i = 1; i <= 20000; ++i) {
    const PtzState s = head.StateAt(At(i * 0.01));
    max_abs = std::max(max_abs, std::abs(s.error.pan_deg));
    EXPECT_LE(std::abs(s.error.tilt_deg), 0.015 + 1e-12);
    max_step = std::max(max_step, std::abs(s.error.pan_deg - prev));
    prev = s.error.pan_deg;
    EXPECT_FALSE(s.moving);
  }
  EXPECT_LE(max_abs, 0.015 + 1e-12);
  EXPECT_GT(max_abs, 0.008);  // really sways
  // Smooth: a 10 ms step moves far less than the amplitude (bound from the top frequency).
  EXPECT_LT(max_step, 0.015 * 2.0 * M_PI * 2.31 * 0.01 / 1.8 + 1e-9);
}

TEST(PtzMechanicsTest, NeverReachesTargetAndReset) {
  PtzMechanics head(TestCamera(), 1, Only(false, false, false), kT0);
  head.SetNeverReachesTarget(true);
  EXPECT_TRUE(head.never_reaches_target());
  head.Command({50.0, 20.0, 0.0}, kT0);
  const PtzState s = head.StateAt(At(100.0));
  EXPECT_TRUE(s.moving);
  EXPECT_NEAR(s.reported.pan_deg, 30.0, 1e-9);  // stalled at 60 % of the way
  EXPECT_NEAR(s.commanded.pan_deg, 50.0, 1e-12);
  head.Stop(At(100.0));
  EXPECT_TRUE(head.StateAt(At(100.3)).moving);  // settling
  EXPECT_FALSE(head.StateAt(At(100.7)).moving);
  head.Reset(At(200.0));
  const PtzState r = head.StateAt(At(200.0));
  EXPECT_FALSE(r.moving);
  EXPECT_NEAR(r.reported.pan_deg, 0.0, 1e-12);
  EXPECT_NEAR(r.reported.tilt_deg, 0.0, 1e-12);
  head.SetNeverReachesTarget(false);
  head.Command({10.0, 0.0, 0.0}, At(200.0));
  EXPECT_NEAR(head.StateAt(At(210.0)).reported.pan_deg, 10.0, 1e-9);
}

}  // namespace
}  // namespace icewatch::sim
