#include "measure/camera_model.h"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

namespace icewatch::measure {
namespace {

LensDatasheet TestLens() {
  LensDatasheet lens;
  lens.width = 1920;
  lens.height = 1080;
  lens.pixel_um = 2.9;
  lens.zoom_curve_mm = {{0.0, 4.8}, {0.5, 40.0}, {1.0, 120.0}};
  lens.k1 = {{0.0, -0.12}, {1.0, -0.01}};
  lens.k2 = {{0.0, 0.03}, {1.0, 0.0}};
  return lens;
}

TEST(CameraModel, InterpolateClampsAndInterpolates) {
  const Curve c = {{0.0, 4.8}, {0.5, 40.0}, {1.0, 120.0}};
  EXPECT_DOUBLE_EQ(InterpolateCurve(c, -1.0), 4.8);
  EXPECT_DOUBLE_EQ(InterpolateCurve(c, 2.0), 120.0);
  EXPECT_NEAR(InterpolateCurve(c, 0.25), 22.4, 1e-12);
  EXPECT_NEAR(InterpolateCurve(c, 0.75), 80.0, 1e-12);
  EXPECT_NEAR(*InvertCurve(c, 80.0), 0.75, 1e-12);
  EXPECT_FALSE(InvertCurve(c, 200.0).has_value());
  EXPECT_THROW(InterpolateCurve({}, 0.0), std::invalid_argument);
}

TEST(CameraModel, IntrinsicsAtZoom) {
  const LensDatasheet lens = TestLens();
  LensCalibration calib;
  calib.focal_scale = 1.01;
  calib.principal_offset_px = {3.0, -2.0};
  const Intrinsics intr = IntrinsicsAtZoom(lens, calib, 0.5);
  EXPECT_NEAR(intr.fx, 40.0 * 1.01 / 0.0029, 1e-9);
  EXPECT_DOUBLE_EQ(intr.fx, intr.fy);
  EXPECT_DOUBLE_EQ(intr.cx, 959.5 + 3.0);
  EXPECT_DOUBLE_EQ(intr.cy, 539.5 - 2.0);
  EXPECT_NEAR(intr.k1, -0.065, 1e-12);
  EXPECT_NEAR(intr.k2, 0.015, 1e-12);
  EXPECT_NEAR(*ZoomForFocal(lens, calib, 40.0 * 1.01), 0.5, 1e-12);
}

TEST(CameraModel, CheckNamesBadField) {
  LensDatasheet lens = TestLens();
  lens.zoom_curve_mm = {{0.0, 10.0}, {1.0, 5.0}};
  try {
    lens.Check();
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("zoom_curve_mm[1]"), std::string::npos) << e.what();
  }
  lens = TestLens();
  lens.pixel_um = 0.0;
  EXPECT_THROW(lens.Check(), std::invalid_argument);
  EXPECT_NO_THROW(TestLens().Check());
}

TEST(CameraModel, DistortUndistortRoundTrip) {
  const Intrinsics intr = IntrinsicsAtZoom(TestLens(), {}, 0.0);  // strongest distortion
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-0.6, 0.6), uy(-0.34, 0.34);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    const Eigen::Vector2d back = Undistort(intr, Distort(intr, p));
    EXPECT_NEAR((back - p).norm(), 0.0, 1e-12);
  }
  // Known value: r = 0.5 -> factor 1 - 0.12*0.25 + 0.03*0.0625.
  const Eigen::Vector2d d = Distort(intr, {0.5, 0.0});
  EXPECT_NEAR(d.x(), 0.5 * (1 - 0.03 + 0.001875), 1e-15);
}

TEST(CameraModel, PixelRayRoundTrip) {
  const Intrinsics intr = IntrinsicsAtZoom(TestLens(), {1.0, {5.0, 4.0}}, 0.2);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uu(0, 1919), uv(0, 1079);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d px(uu(rng), uv(rng));
    const Eigen::Vector3d ray = CamRayFromPixel(intr, px);
    EXPECT_DOUBLE_EQ(ray.z(), 1.0);
    const auto back = PixelFromCamPoint(intr, 7.5 * ray);
    ASSERT_TRUE(back.has_value());
    EXPECT_NEAR((*back - px).norm(), 0.0, 1e-8);
  }
  // The principal point maps to the optical axis.
  const Eigen::Vector3d axis = CamRayFromPixel(intr, {intr.cx, intr.cy});
  EXPECT_NEAR(axis.head<2>().norm(), 0.0, 1e-15);
  EXPECT_FALSE(PixelFromCamPoint(intr, {0.1, 0.1, -1.0}).has_value());
  EXPECT_FALSE(PixelFromCamPoint(intr, {0.1, 0.1, 0.0}).has_value());
}

}  // namespace
}  // namespace icewatch::measure
