// Monocular ground-plane ranging: the seed study's formulas (reference mode) and the exact ray
// model (DESIGN.md section 3). Radians inside; the CLI converts.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "measure/ptz_pose.h"

namespace icewatch::measure {

// Inputs of the seed formulas: camera height above the surface, optical-axis depression, and a
// pixel relative to the principal point with the focal lengths in pixels.
struct SeedRangingInput {
  double height_m = 0.0;
  double depression_rad = 0.0;
  double u = 0.0, v = 0.0;    // pixel
  double cx = 0.0, cy = 0.0;  // principal point (u0, v0)
  double fx = 1.0, fy = 1.0;
};

struct MonoRange {
  bool ok = false;
  const char* failure = "";         // why not ok
  double ground_distance_m = 0.0;   // Y: along the optical axis' horizontal direction
  double lateral_m = 0.0;           // X: to the right of it
  double ray_depression_rad = 0.0;  // depression of the pixel's ray (vertical model)
};

// Seed formulas: Y = H / tan(alpha - atan((v - v0)/fy)),
// X = (u - u0) H / ( sqrt(fx^2 + (v - v0)^2) sin(alpha - atan((v - v0)/fy)) ).
// A ray at or above the horizon (alpha - atan(...) <= 0) is not ok.
MonoRange SeedMonoRange(const SeedRangingInput& in);

// Exact ray model: the pixel's ground point expressed in the camera's horizontal frame
// (Y forward along the optical-axis azimuth, X to the right), from the camera foot.
MonoRange ExactMonoRange(const CameraView& view, const Eigen::Vector2d& pixel, double surface_up_m);

// Range precision of the vertical model: sigma_Y = (Y^2 + H^2) / H * sigma_theta.
double MonoRangeSigma(double ground_distance_m, double height_m, double sigma_theta_rad);

}  // namespace icewatch::measure
