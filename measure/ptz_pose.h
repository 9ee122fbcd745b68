// PTZ pose: mount offsets + pan/tilt/roll -> rotation ENU <- camera; pixel <-> ground point on
// the surface plane; aiming a camera at a ground point at a wanted ground sampling distance.
// Conventions (DESIGN.md section 2): azimuth clockwise from north = pan_zero + pan; depression
// positive down = tilt + tilt_offset; roll about the optical axis, positive clockwise seen from
// behind (the right axis dips). Order: azimuth about up, depression about the camera right axis,
// roll about the optical axis. Degrees at the boundary (structs named *_deg), radians inside.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "measure/camera_model.h"

namespace icewatch::measure {

// Installation offsets of one camera head (calibrated).
struct MountOffsets {
  double pan_zero_azimuth_deg = 0.0;  // azimuth of the optical axis at pan = 0
  double tilt_offset_deg = 0.0;       // added to the reported tilt to give depression
  double roll_deg = 0.0;
};

// Pose of the optical axis in ENU, radians.
struct ViewAngles {
  double azimuth_rad = 0.0;     // clockwise from north
  double depression_rad = 0.0;  // below the horizon
  double roll_rad = 0.0;        // clockwise seen from behind
};

// Reported pan/tilt (degrees) + mount offsets -> optical-axis angles.
ViewAngles ViewAnglesFromPtz(const MountOffsets& mount, double pan_deg, double tilt_deg);

// Rotation taking camera-frame vectors to ENU.
Eigen::Matrix3d EnuFromCam(const ViewAngles& view);
Eigen::Matrix3d EnuFromCam(double azimuth_rad, double depression_rad, double roll_rad);

// A full camera at one moment: where it is, how it points, its intrinsics.
struct CameraView {
  Eigen::Vector3d center_in_enu = Eigen::Vector3d::Zero();
  ViewAngles angles;
  Intrinsics intrinsics;
  Eigen::Matrix3d EnuFromCamRotation() const { return EnuFromCam(angles); }
};

// Pixel -> unit ray in ENU.
Eigen::Vector3d EnuRayFromPixel(const CameraView& view, const Eigen::Vector2d& pixel);

enum class GroundStatus {
  kOk,
  kAtOrAboveHorizon,  // the ray never reaches the surface
  kCameraNotAbove,    // the camera is at or below the surface plane
};
const char* GroundStatusName(GroundStatus status);

struct GroundHit {
  GroundStatus status = GroundStatus::kOk;
  Eigen::Vector3d point_in_enu = Eigen::Vector3d::Zero();  // valid when ok()
  double slant_range_m = 0.0;
  bool ok() const { return status == GroundStatus::kOk; }
};

// Intersects a ray from center with the plane up = surface_up_m. Rays whose downward component
// is below min_down (|d| = 1) are treated as at the horizon: no ground point.
GroundHit IntersectSurface(const Eigen::Vector3d& center_in_enu, const Eigen::Vector3d& ray_in_enu,
                           double surface_up_m, double min_down = 1e-9);
GroundHit GroundPointFromPixel(const CameraView& view, const Eigen::Vector2d& pixel,
                               double surface_up_m);

enum class ProjectStatus { kOk, kBehindCamera, kOutsideImage };
const char* ProjectStatusName(ProjectStatus status);

struct Projection {
  ProjectStatus status = ProjectStatus::kOk;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // also set for kOutsideImage
  bool ok() const { return status == ProjectStatus::kOk; }
};

// ENU point -> pixel (distortion applied).
Projection PixelFromEnuPoint(const CameraView& view, const Eigen::Vector3d& point_in_enu);

// The pan/tilt/zoom that puts a ground point on the optical axis at a wanted ground sampling
// distance. GSD here is the lateral footprint of one pixel (slant range / fx); the radial
// footprint is larger by 1 / sin(depression).
struct AimResult {
  double pan_deg = 0.0;  // in [-180, 180)
  double tilt_deg = 0.0;
  double zoom = 0.0;      // normalised, clamped to [0, 1]
  double focal_mm = 0.0;  // nominal focal length wanted (before focal_scale)
  double achieved_gsd_m = 0.0;
  bool zoom_in_range = true;  // false if the lens cannot reach the wanted GSD (zoom clamped)
  double slant_range_m = 0.0;
};
AimResult AimAtGroundPoint(const Eigen::Vector3d& center_in_enu, const MountOffsets& mount,
                           const LensDatasheet& lens, const LensCalibration& calib,
                           const Eigen::Vector3d& target_in_enu, double gsd_m);

double DegToRad(double deg);
double RadToDeg(double rad);
// Wraps an angle in degrees to [-180, 180).
double WrapDeg180(double deg);

}  // namespace icewatch::measure
