#include "measure/ptz_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

namespace icewatch::measure {
namespace {

LensDatasheet TestLens() {
  LensDatasheet lens;
  lens.zoom_curve_mm = {{0.0, 4.8}, {1.0, 120.0}};
  lens.k1 = {{0.0, -0.05}, {1.0, 0.0}};
  lens.k2 = {{0.0, 0.0}, {1.0, 0.0}};
  return lens;
}

TEST(PtzPose, AxesAtKnownAngles) {
  // Azimuth 0, depression 0, roll 0: looking north, right = east, image down = -up.
  Eigen::Matrix3d r = EnuFromCam(0.0, 0.0, 0.0);
  EXPECT_TRUE(r.col(2).isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_TRUE(r.col(0).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(r.col(1).isApprox(Eigen::Vector3d(0, 0, -1)));
  // Azimuth 90 (east), 30 deg down.
  r = EnuFromCam(DegToRad(90), DegToRad(30), 0.0);
  EXPECT_NEAR((r.col(2) - Eigen::Vector3d(std::cos(DegToRad(30)), 0, -0.5)).norm(), 0, 1e-12);
  EXPECT_NEAR((r.col(0) - Eigen::Vector3d(0, -1, 0)).norm(), 0, 1e-12);  // right = south
  // Roll +10 deg: the right axis dips.
  r = EnuFromCam(0.0, 0.0, DegToRad(10));
  EXPECT_NEAR(r.col(0).z(), -std::sin(DegToRad(10)), 1e-12);
  EXPECT_NEAR(r.col(2).y(), 1.0, 1e-12);  // optical axis unchanged
}

TEST(PtzPose, RotationIsProper) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-3.0, 3.0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d r = EnuFromCam(a(rng), a(rng) / 2, a(rng) / 10);
    EXPECT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  }
}

TEST(PtzPose, MountOffsetsApply) {
  const MountOffsets mount{100.0, 1.5, -0.2};
  const ViewAngles v = ViewAnglesFromPtz(mount, 20.0, 3.0);
  EXPECT_NEAR(RadToDeg(v.azimuth_rad), 120.0, 1e-12);
  EXPECT_NEAR(RadToDeg(v.depression_rad), 4.5, 1e-12);
  EXPECT_NEAR(RadToDeg(v.roll_rad), -0.2, 1e-12);
}

CameraView TestView() {
  CameraView view;
  view.center_in_enu = {10.0, -20.0, 110.0};
  view.angles = {DegToRad(35.0), DegToRad(4.0), DegToRad(0.3)};
  view.intrinsics = IntrinsicsAtZoom(TestLens(), {}, 0.3);
  return view;
}

TEST(PtzPose, PrincipalPointHitsExpectedGround) {
  const CameraView view = TestView();
  const GroundHit hit = GroundPointFromPixel(view, {view.intrinsics.cx, view.intrinsics.cy}, 100.0);
  ASSERT_TRUE(hit.ok());
  const double dist = 10.0 / std::tan(DegToRad(4.0));
  EXPECT_NEAR(hit.point_in_enu.x(), 10.0 + dist * std::sin(DegToRad(35)), 1e-9);
  EXPECT_NEAR(hit.point_in_enu.y(), -20.0 + dist * std::cos(DegToRad(35)), 1e-9);
  EXPECT_DOUBLE_EQ(hit.point_in_enu.z(), 100.0);
}

TEST(PtzPose, GroundPixelRoundTrip) {
  const CameraView view = TestView();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uu(0, 1919), uv(600, 1079);
  int tested = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector2d px(uu(rng), uv(rng));
    const GroundHit hit = GroundPointFromPixel(view, px, 100.0);
    if (!hit.ok()) continue;
    ++tested;
    const Projection p = PixelFromEnuPoint(view, hit.point_in_enu);
    ASSERT_TRUE(p.ok()) << ProjectStatusName(p.status);
    EXPECT_NEAR((p.pixel - px).norm(), 0.0, 1e-6);
  }
  EXPECT_GT(tested, 250);
}

TEST(PtzPose, HorizonGivesNoGroundPoint) {
  CameraView view = TestView();
  view.intrinsics = IntrinsicsAtZoom(TestLens(), {}, 0.0);
  // The top row of a camera looking 4 deg down with a ~36 deg vertical field sees sky.
  GroundHit hit = GroundPointFromPixel(view, {960.0, 0.0}, 100.0);
  EXPECT_EQ(hit.status, GroundStatus::kAtOrAboveHorizon);
  // Exactly horizontal ray.
  hit = IntersectSurface({0, 0, 10}, {0, 1, 0}, 0.0);
  EXPECT_EQ(hit.status, GroundStatus::kAtOrAboveHorizon);
  EXPECT_FALSE(hit.ok());
  hit = IntersectSurface({0, 0, 10}, {0, 1, 1e-3}, 0.0);
  EXPECT_EQ(hit.status, GroundStatus::kAtOrAboveHorizon);
  hit = IntersectSurface({0, 0, -1}, {0, 1, -0.5}, 0.0);
  EXPECT_EQ(hit.status, GroundStatus::kCameraNotAbove);
}

TEST(PtzPose, ProjectionStatuses) {
  const CameraView view = TestView();
  const Eigen::Vector3d behind = view.center_in_enu - 100.0 * view.EnuFromCamRotation().col(2);
  EXPECT_EQ(PixelFromEnuPoint(view, behind).status, ProjectStatus::kBehindCamera);
  const Eigen::Vector3d far_right = view.center_in_enu + 100.0 * view.EnuFromCamRotation().col(2) +
                                    200.0 * view.EnuFromCamRotation().col(0);
  EXPECT_EQ(PixelFromEnuPoint(view, far_right).status, ProjectStatus::kOutsideImage);
}

TEST(PtzPose, AimCentresTargetAtGsd) {
  const LensDatasheet lens = TestLens();
  const LensCalibration calib{1.02, {4.0, -3.0}};
  const MountOffsets mount{250.0, 0.7, 0.1};
  const Eigen::Vector3d center(5.0, 0.0, 111.0);
  const Eigen::Vector3d target(-150.0, 220.0, 100.0);
  const AimResult aim = AimAtGroundPoint(center, mount, lens, calib, target, 0.05);
  EXPECT_TRUE(aim.zoom_in_range);
  EXPECT_NEAR(aim.achieved_gsd_m, 0.05, 1e-9);
  EXPECT_GE(aim.pan_deg, -180.0);
  EXPECT_LT(aim.pan_deg, 180.0);
  CameraView view;
  view.center_in_enu = center;
  view.angles = ViewAnglesFromPtz(mount, aim.pan_deg, aim.tilt_deg);
  view.intrinsics = IntrinsicsAtZoom(lens, calib, aim.zoom);
  const Projection p = PixelFromEnuPoint(view, target);
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(p.pixel.x(), view.intrinsics.cx, 1e-6);
  EXPECT_NEAR(p.pixel.y(), view.intrinsics.cy, 1e-6);
  // A GSD finer than the longest focal length allows: clamped and flagged.
  const AimResult fine = AimAtGroundPoint(center, mount, lens, calib, target, 1e-4);
  EXPECT_FALSE(fine.zoom_in_range);
  EXPECT_DOUBLE_EQ(fine.zoom, 1.0);
  EXPECT_GT(fine.achieved_gsd_m, 1e-4);
}

TEST(PtzPose, WrapDeg) {
  EXPECT_DOUBLE_EQ(WrapDeg180(190.0), -170.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(-190.0), 170.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(180.0), -180.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(45.0), 45.0);
}

}  // namespace
}  // namespace icewatch::measure
