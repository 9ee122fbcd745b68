#include "measure/coarse_mount.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace icewatch::measure {
namespace {

LensDatasheet TestLens() {
  LensDatasheet lens;
  lens.zoom_curve_mm = {{0.0, 4.8}, {0.1, 9.6}, {0.25, 21.0}, {0.5, 45.0}, {1.0, 120.0}};
  lens.k1 = {{0.0, -0.28}, {0.25, -0.05}, {1.0, 0.0}};
  lens.k2 = {{0.0, 0.07}, {1.0, 0.0}};
  return lens;
}

// Where a camera with this mount (nominal lens) sees p at the reported pose.
Projection See(const Eigen::Vector3d& center, const LensDatasheet& lens, const MountOffsets& m,
               double pan, double tilt, double zoom, const Eigen::Vector3d& p) {
  CameraView view;
  view.center_in_enu = center;
  view.angles = ViewAnglesFromPtz(m, pan, tilt);
  view.intrinsics = IntrinsicsAtZoom(lens, LensCalibration{}, zoom);
  return PixelFromEnuPoint(view, p);
}

// Reported pan/tilt that put p at fraction (fx, fy) of the half field of view off the centre.
void PoseShowing(const Eigen::Vector3d& center, const LensDatasheet& lens, const MountOffsets& m,
                 const Eigen::Vector3d& p, double zoom, double fx, double fy, double* pan,
                 double* tilt) {
  const Eigen::Vector3d d = p - center;
  const double az = RadToDeg(std::atan2(d.x(), d.y()));
  const double dep = RadToDeg(std::atan2(-d.z(), d.head<2>().norm()));
  const Intrinsics k = IntrinsicsAtZoom(lens, LensCalibration{}, zoom);
  const double hh = RadToDeg(std::atan(0.5 * k.width / k.fx));
  const double hv = RadToDeg(std::atan(0.5 * k.height / k.fy));
  *pan = WrapDeg180(az - m.pan_zero_azimuth_deg - fx * hh);
  *tilt = dep - m.tilt_offset_deg - fy * hv;
}

TEST(CoarseMountTest, SingleSightingGivesTheMountExactly) {
  const LensDatasheet lens = TestLens();
  const Eigen::Vector3d center(-90, -125, 8.2);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 200; ++t) {
    MountOffsets m;
    m.pan_zero_azimuth_deg = 360.0 * u(rng);
    m.tilt_offset_deg = -3.0 + 6.0 * u(rng);
    const Eigen::Vector3d gcp(center.x() + 400 * (u(rng) - 0.5), center.y() + 400 * (u(rng) - 0.5),
                              0.3 + u(rng));
    const double zoom = 0.3 * u(rng);
    double pan, tilt;
    PoseShowing(center, lens, m, gcp, zoom, 1.6 * (u(rng) - 0.5), 1.6 * (u(rng) - 0.5), &pan,
                &tilt);
    const Projection p = See(center, lens, m, pan, tilt, zoom, gcp);
    ASSERT_TRUE(p.ok());
    MountSighting s{"g", gcp, p.pixel, pan, tilt, zoom, 0};
    MountOffsets got;
    ASSERT_TRUE(MountFromSighting(center, lens, s, &got));
    EXPECT_NEAR(WrapDeg180(got.pan_zero_azimuth_deg - m.pan_zero_azimuth_deg), 0.0, 1e-6);
    EXPECT_NEAR(got.tilt_offset_deg, m.tilt_offset_deg, 1e-6);
    EXPECT_GE(got.pan_zero_azimuth_deg, 0.0);
    EXPECT_LT(got.pan_zero_azimuth_deg, 360.0);
  }
}

TEST(CoarseMountTest, ConsensusIgnoresAFalseMarkerAndAveragesAcrossNorth) {
  const LensDatasheet lens = TestLens();
  const Eigen::Vector3d center(70, -122, 10.5);
  MountOffsets truth;
  truth.pan_zero_azimuth_deg = 359.8;  // the mean must not fall at 180
  truth.tilt_offset_deg = 1.2;
  const std::vector<Eigen::Vector3d> gcps = {{135, -105, 0.5}, {158, 40, 0.6}, {-40, 118, 0.8}};
  std::vector<MountSighting> s;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);  // deg of pointing per frame
  for (std::size_t g = 0; g < gcps.size(); ++g) {
    for (int k = 0; k < 2; ++k) {
      double pan, tilt;
      PoseShowing(center, lens, truth, gcps[g], 0.2, k == 0 ? 0.5 : -0.4, 0.3, &pan, &tilt);
      MountOffsets moved = truth;
      moved.pan_zero_azimuth_deg += noise(rng);
      moved.tilt_offset_deg += noise(rng);
      const Projection p = See(center, lens, moved, pan, tilt, 0.2, gcps[g]);
      ASSERT_TRUE(p.ok());
      s.push_back({"gcp-" + std::to_string(g), gcps[g], p.pixel, pan, tilt, 0.2, 2 * int(g) + k});
    }
  }
  // A false detection: gcp-0's id in a frame looking elsewhere.
  s.push_back({"gcp-0", gcps[0], Eigen::Vector2d(900, 500), 120.0, 3.0, 0.2, 9});
  const CoarseMount cm = SolveCoarseMount(center, lens, s);
  ASSERT_TRUE(cm.ok) << cm.problem;
  EXPECT_EQ(cm.gcps, 3);
  EXPECT_EQ(cm.inliers.size(), 6u);
  EXPECT_NEAR(WrapDeg180(cm.mount.pan_zero_azimuth_deg - truth.pan_zero_azimuth_deg), 0.0, 0.1);
  EXPECT_NEAR(cm.mount.tilt_offset_deg, truth.tilt_offset_deg, 0.1);
  EXPECT_LT(cm.rms_deg, 0.2);
  EXPECT_GT(cm.rms_px, 0.0);
  EXPECT_LT(cm.rms_px, 20.0);
}

TEST(CoarseMountTest, SaysWhyWhenTooFewGcpsAgree) {
  const LensDatasheet lens = TestLens();
  const Eigen::Vector3d center(0, 0, 10);
  MountOffsets truth;
  truth.pan_zero_azimuth_deg = 95.0;
  const Eigen::Vector3d a(100, 50, 0.5), b(-80, 120, 0.5);
  double pan, tilt;
  PoseShowing(center, lens, truth, a, 0.1, 0.0, 0.0, &pan, &tilt);
  const Projection pa = See(center, lens, truth, pan, tilt, 0.1, a);
  std::vector<MountSighting> one = {{"a", a, pa.pixel, pan, tilt, 0.1, 0}};
  CoarseMount cm = SolveCoarseMount(center, lens, one);
  EXPECT_FALSE(cm.ok);
  EXPECT_NE(cm.problem.find("1 GCP(s) found, 2 needed"), std::string::npos) << cm.problem;
  // b seen under another mount (its survey coordinates wrong by 40 deg of bearing).
  MountOffsets other = truth;
  other.pan_zero_azimuth_deg += 40.0;
  PoseShowing(center, lens, other, b, 0.1, 0.0, 0.0, &pan, &tilt);
  const Projection pb = See(center, lens, other, pan, tilt, 0.1, b);
  one.push_back({"b", b, pb.pixel, pan, tilt, 0.1, 1});
  cm = SolveCoarseMount(center, lens, one);
  EXPECT_FALSE(cm.ok);
  EXPECT_NE(cm.problem.find("no mount"), std::string::npos) << cm.problem;
  CoarseMountOptions one_gcp;
  one_gcp.min_gcps = 1;
  EXPECT_TRUE(SolveCoarseMount(center, lens, one, one_gcp).ok);
}

// Whatever the pan zero and the tilt offset (within the prior), some sweep frame shows each of
// the GCPs the sweep is planned for whole, with its marker at about marker_px.
TEST(CoarseMountTest, SweepShowsTheNearestGcpsForAnyPanZero) {
  const LensDatasheet lens = TestLens();
  const Eigen::Vector3d center(-90, -125, 8.24);
  const std::vector<Eigen::Vector3d> gcps = {{-162, -60, 0.6}, {-158, 80, 0.5}, {-40, 118, 0.8},
                                             {90, 112, 0.7},   {158, 40, 0.6},  {135, -105, 0.5},
                                             {-10, -118, 0.4}};
  MountSweepOptions opt;
  const MountSweepPlan plan = PlanMountSweep(center, lens, gcps, -5.0, 90.0, opt);
  ASSERT_EQ(plan.gcps_resolved.size(), 3u);
  EXPECT_EQ(plan.poses.size(), static_cast<std::size_t>(plan.rows * plan.frames_per_row));
  EXPECT_GT(plan.zoom, 0.0);
  EXPECT_LT(plan.poses.size(), 120u);
  // The nearest three: gcp-7 (80 m), gcp-1 (97 m), gcp-2 (216 m).
  EXPECT_EQ(plan.gcps_resolved[0], 6);
  EXPECT_EQ(plan.gcps_resolved[1], 0);
  EXPECT_EQ(plan.gcps_resolved[2], 1);
  for (double pz = 0.0; pz < 360.0; pz += 7.3) {
    for (double to : {-3.0, 0.0, 3.0}) {
      MountOffsets m;
      m.pan_zero_azimuth_deg = pz;
      m.tilt_offset_deg = to;
      for (int g : plan.gcps_resolved) {
        bool shown = false;
        for (const SweepPose& pose : plan.poses) {
          const Projection p = See(center, lens, m, pose.pan_deg, pose.tilt_deg, pose.zoom, gcps[g]);
          const Intrinsics k = IntrinsicsAtZoom(lens, LensCalibration{}, pose.zoom);
          // The marker's half side inside the frame.
          const double half = 0.5 * k.fx * opt.marker_side_m / (gcps[g] - center).norm();
          if (p.ok() && k.Contains(p.pixel, half + 1.0)) {
            shown = true;
            EXPECT_GE(2.0 * half, 0.9 * opt.marker_px);
          }
        }
        EXPECT_TRUE(shown) << "pan zero " << pz << " tilt offset " << to << " gcp " << g;
      }
    }
  }
}

TEST(CoarseMountTest, OptionsNameTheBadField) {
  MountSweepOptions s;
  s.overlap = 0.95;
  try {
    s.Check();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos);
  }
  CoarseMountOptions c;
  c.min_gcps = 0;
  EXPECT_THROW(c.Check(), std::invalid_argument);
  EXPECT_THROW(PlanMountSweep(Eigen::Vector3d::Zero(), TestLens(), {}, -5, 90),
               std::invalid_argument);
}

}  // namespace
}  // namespace icewatch::measure
