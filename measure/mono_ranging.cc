#include "measure/mono_ranging.h"

#include <algorithm>
#include <cmath>

namespace icewatch::measure {

MonoRange SeedMonoRange(const SeedRangingInput& in) {
  MonoRange r;
  if (!(in.height_m > 0.0)) {
    r.failure = "height must be > 0";
    return r;
  }
  if (!(in.fx > 0.0) || !(in.fy > 0.0)) {
    r.failure = "focal lengths must be > 0";
    return r;
  }
  const double dv = in.v - in.cy;
  const double angle = in.depression_rad - std::atan(dv / in.fy);
  r.ray_depression_rad = angle;
  if (!(angle > 1e-12)) {
    r.failure = "ray at or above the horizon: no ground point";
    return r;
  }
  r.ground_distance_m = in.height_m / std::tan(angle);
  r.lateral_m =
      (in.u - in.cx) * in.height_m / (std::sqrt(in.fx * in.fx + dv * dv) * std::sin(angle));
  r.ok = true;
  return r;
}

MonoRange ExactMonoRange(const CameraView& view, const Eigen::Vector2d& pixel,
                         double surface_up_m) {
  MonoRange r;
  const Eigen::Vector3d ray = EnuRayFromPixel(view, pixel);
  r.ray_depression_rad = std::asin(std::clamp(-ray.z(), -1.0, 1.0));
  const GroundHit hit = IntersectSurface(view.center_in_enu, ray, surface_up_m);
  if (!hit.ok()) {
    r.failure = GroundStatusName(hit.status);
    return r;
  }
  const Eigen::Vector2d offset = (hit.point_in_enu - view.center_in_enu).head<2>();
  const double az = view.angles.azimuth_rad;
  const Eigen::Vector2d fwd(std::sin(az), std::cos(az));
  const Eigen::Vector2d right(std::cos(az), -std::sin(az));
  r.ground_distance_m = offset.dot(fwd);
  r.lateral_m = offset.dot(right);
  r.ok = true;
  return r;
}

double MonoRangeSigma(double ground_distance_m, double height_m, double sigma_theta_rad) {
  return (ground_distance_m * ground_distance_m + height_m * height_m) / height_m * sigma_theta_rad;
}

}  // namespace icewatch::measure
