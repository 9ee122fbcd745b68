#include "measure/ptz_pose.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace icewatch::measure {

double DegToRad(double deg) { return deg * std::numbers::pi / 180.0; }
double RadToDeg(double rad) { return rad * 180.0 / std::numbers::pi; }
double WrapDeg180(double deg) {
  double w = std::fmod(deg + 180.0, 360.0);
  if (w < 0) w += 360.0;
  return w - 180.0;
}

ViewAngles ViewAnglesFromPtz(const MountOffsets& mount, double pan_deg, double tilt_deg) {
  ViewAngles v;
  v.azimuth_rad = DegToRad(mount.pan_zero_azimuth_deg + pan_deg);
  v.depression_rad = DegToRad(tilt_deg + mount.tilt_offset_deg);
  v.roll_rad = DegToRad(mount.roll_deg);
  return v;
}

Eigen::Matrix3d EnuFromCam(double azimuth_rad, double depression_rad, double roll_rad) {
  // Built from the axes directly (clearer than composing elementary rotations):
  // horizontal forward and right after the azimuth, then pitch down, then roll.
  const Eigen::Vector3d up(0, 0, 1);
  const Eigen::Vector3d fwd_h(std::sin(azimuth_rad), std::cos(azimuth_rad), 0.0);
  const Eigen::Vector3d right_h(std::cos(azimuth_rad), -std::sin(azimuth_rad), 0.0);
  const double cd = std::cos(depression_rad), sd = std::sin(depression_rad);
  const Eigen::Vector3d z = cd * fwd_h - sd * up;    // optical axis
  const Eigen::Vector3d y0 = -cd * up - sd * fwd_h;  // image down before roll
  const double cr = std::cos(roll_rad), sr = std::sin(roll_rad);
  const Eigen::Vector3d x = cr * right_h + sr * y0;  // right axis dips for roll > 0
  const Eigen::Vector3d y = -sr * right_h + cr * y0;
  Eigen::Matrix3d enu_from_cam;
  enu_from_cam.col(0) = x;
  enu_from_cam.col(1) = y;
  enu_from_cam.col(2) = z;
  return enu_from_cam;
}

Eigen::Matrix3d EnuFromCam(const ViewAngles& view) {
  return EnuFromCam(view.azimuth_rad, view.depression_rad, view.roll_rad);
}

Eigen::Vector3d EnuRayFromPixel(const CameraView& view, const Eigen::Vector2d& pixel) {
  return (view.EnuFromCamRotation() * CamRayFromPixel(view.intrinsics, pixel)).normalized();
}

const char* GroundStatusName(GroundStatus status) {
  switch (status) {
    case GroundStatus::kOk:
      return "ok";
    case GroundStatus::kAtOrAboveHorizon:
      return "ray at or above the horizon: no ground point";
    case GroundStatus::kCameraNotAbove:
      return "camera not above the surface plane";
  }
  return "unknown";
}

GroundHit IntersectSurface(const Eigen::Vector3d& center_in_enu, const Eigen::Vector3d& ray_in_enu,
                           double surface_up_m, double min_down) {
  GroundHit hit;
  const double height = center_in_enu.z() - surface_up_m;
  if (!(height > 0.0)) {
    hit.status = GroundStatus::kCameraNotAbove;
    return hit;
  }
  const Eigen::Vector3d d = ray_in_enu.normalized();
  if (!(-d.z() > min_down)) {
    hit.status = GroundStatus::kAtOrAboveHorizon;
    return hit;
  }
  const double s = height / -d.z();
  hit.point_in_enu = center_in_enu + s * d;
  hit.point_in_enu.z() = surface_up_m;  // exact, not rounded
  hit.slant_range_m = s;
  return hit;
}

GroundHit GroundPointFromPixel(const CameraView& view, const Eigen::Vector2d& pixel,
                               double surface_up_m) {
  return IntersectSurface(view.center_in_enu, EnuRayFromPixel(view, pixel), surface_up_m);
}

const char* ProjectStatusName(ProjectStatus status) {
  switch (status) {
    case ProjectStatus::kOk:
      return "ok";
    case ProjectStatus::kBehindCamera:
      return "point behind the camera";
    case ProjectStatus::kOutsideImage:
      return "point outside the image";
  }
  return "unknown";
}

Projection PixelFromEnuPoint(const CameraView& view, const Eigen::Vector3d& point_in_enu) {
  Projection p;
  const Eigen::Vector3d point_in_cam =
      view.EnuFromCamRotation().transpose() * (point_in_enu - view.center_in_enu);
  const auto pixel = PixelFromCamPoint(view.intrinsics, point_in_cam);
  if (!pixel) {
    p.status = ProjectStatus::kBehindCamera;
    return p;
  }
  p.pixel = *pixel;
  if (!view.intrinsics.Contains(p.pixel)) p.status = ProjectStatus::kOutsideImage;
  return p;
}

AimResult AimAtGroundPoint(const Eigen::Vector3d& center_in_enu, const MountOffsets& mount,
                           const LensDatasheet& lens, const LensCalibration& calib,
                           const Eigen::Vector3d& target_in_enu, double gsd_m) {
  if (!(gsd_m > 0.0)) {
    throw std::invalid_argument("AimAtGroundPoint: gsd_m must be > 0, got " +
                                std::to_string(gsd_m));
  }
  const Eigen::Vector3d d = target_in_enu - center_in_enu;
  const double horizontal = d.head<2>().norm();
  if (horizontal <= 0.0 && d.z() == 0.0) {
    throw std::invalid_argument("AimAtGroundPoint: target coincides with the camera centre");
  }
  AimResult aim;
  const double azimuth_deg = RadToDeg(std::atan2(d.x(), d.y()));
  const double depression_deg = RadToDeg(std::atan2(-d.z(), horizontal));
  aim.pan_deg = WrapDeg180(azimuth_deg - mount.pan_zero_azimuth_deg);
  aim.tilt_deg = depression_deg - mount.tilt_offset_deg;
  aim.slant_range_m = d.norm();
  // Lateral GSD = range / fx = range * pixel_mm / (focal_nominal * focal_scale).
  const double pixel_mm = lens.pixel_um * 1e-3;
  aim.focal_mm = aim.slant_range_m * pixel_mm / (gsd_m * calib.focal_scale);
  const auto zoom = ZoomForFocal(lens, calib, aim.focal_mm * calib.focal_scale);
  if (zoom) {
    aim.zoom = *zoom;
  } else {
    aim.zoom_in_range = false;
    aim.zoom = aim.focal_mm < lens.zoom_curve_mm.front().second ? lens.zoom_curve_mm.front().first
                                                                : lens.zoom_curve_mm.back().first;
  }
  aim.zoom = std::clamp(aim.zoom, 0.0, 1.0);
  const Intrinsics intr = IntrinsicsAtZoom(lens, calib, aim.zoom);
  aim.achieved_gsd_m = aim.slant_range_m / intr.fx;
  return aim;
}

}  // namespace icewatch::measure
