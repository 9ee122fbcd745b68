// Camera intrinsics from a lens datasheet plus calibration, radial distortion, pixel <-> ray.
// Conventions (DESIGN.md section 2): camera frame x right, y down, z forward; image u right,
// v down, pixel centres at integer coordinates; OpenCV radial model on normalised coordinates.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <utility>
#include <vector>

namespace icewatch::measure {

// A piecewise-linear curve [[x, y], ...] with x strictly increasing.
using Curve = std::vector<std::pair<double, double>>;

// Linear interpolation; clamps to the end values outside the range. Empty curve: throws.
double InterpolateCurve(const Curve& curve, double x);
// Inverse of a strictly monotonic curve: the x with curve(x) = y, or nullopt if y is outside
// the curve's range.
std::optional<double> InvertCurve(const Curve& curve, double y);

// What the datasheets tell: sensor and lens.
struct LensDatasheet {
  int width = 1920;
  int height = 1080;
  double pixel_um = 2.9;
  Curve zoom_curve_mm;  // normalised zoom (0..1) -> focal length, monotonic increasing
  Curve k1;             // normalised zoom -> k1
  Curve k2;             // normalised zoom -> k2
  // Throws std::invalid_argument naming the bad field and value.
  void Check() const;
};

// Per-camera calibration of the lens (from ground control points).
struct LensCalibration {
  double focal_scale = 1.0;                                       // true focal = nominal x this
  Eigen::Vector2d principal_offset_px = Eigen::Vector2d::Zero();  // added to the image centre
};

// Pinhole + radial distortion at one zoom.
struct Intrinsics {
  int width = 0;
  int height = 0;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double k1 = 0.0;
  double k2 = 0.0;
  bool Contains(const Eigen::Vector2d& pixel, double margin_px = 0.0) const;
};

// fx = fy = focal_mm * focal_scale / pixel_mm; principal = ((W-1)/2, (H-1)/2) + offset.
// zoom is clamped to [0, 1].
Intrinsics IntrinsicsAtZoom(const LensDatasheet& lens, const LensCalibration& calib, double zoom);

// The normalised zoom that gives focal length focal_mm (nominal x focal_scale), nullopt if the
// lens cannot reach it.
std::optional<double> ZoomForFocal(const LensDatasheet& lens, const LensCalibration& calib,
                                   double focal_mm);

// x_d = x (1 + k1 r^2 + k2 r^4) on normalised coordinates.
Eigen::Vector2d Distort(const Intrinsics& intr, const Eigen::Vector2d& undistorted);
// Inverse of Distort by fixed-point iteration (converges for the mild distortion of PTZ lenses;
// falls back to Newton steps if needed).
Eigen::Vector2d Undistort(const Intrinsics& intr, const Eigen::Vector2d& distorted);

// Pixel -> ray in the camera frame (x, y, 1) (undistorted normalised coordinates, z = 1).
Eigen::Vector3d CamRayFromPixel(const Intrinsics& intr, const Eigen::Vector2d& pixel);
// Point (or direction) in the camera frame -> pixel; nullopt if z <= 0 (behind the camera).
std::optional<Eigen::Vector2d> PixelFromCamPoint(const Intrinsics& intr,
                                                 const Eigen::Vector3d& point_in_cam);

}  // namespace icewatch::measure
