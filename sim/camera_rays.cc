#include "sim/camera_rays.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace icewatch::sim {
namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr int kLutSize = 4096;
}  // namespace

Eigen::Vector2d CameraRays::Distort(double xu, double yu) const {
  double ru = std::sqrt(xu * xu + yu * yu);
  if (ru > ru_max && ru > 0.0) {
    xu *= ru_max / ru;
    yu *= ru_max / ru;
    ru = ru_max;
  }
  const double r2 = ru * ru;
  const double s = 1.0 + k.k1 * r2 + k.k2 * r2 * r2;
  return {k.f_px * xu * s + k.cx, k.f_px * yu * s + k.cy};
}

CameraRays MakeCameraRays(const ScenarioCamera& camera, const TruePointing& pointing) {
  CameraRays c;
  c.k = TrueIntrinsicsAt(camera, pointing.zoom);
  c.width = camera.sensor.width;
  c.height = camera.sensor.height;
  c.centre_enu = camera.enu;

  // Azimuth about up, then depression about the camera's right axis, then roll about the
  // optical axis (DESIGN.md section 2).
  const double a = pointing.azimuth_deg * kDegToRad;
  const double d = pointing.depression_deg * kDegToRad;
  const double r = pointing.roll_deg * kDegToRad;
  c.forward = Eigen::Vector3d(std::sin(a) * std::cos(d), std::cos(a) * std::cos(d), -std::sin(d));
  const Eigen::Vector3d right0(std::cos(a), -std::sin(a), 0.0);
  const Eigen::Vector3d down0 = c.forward.cross(right0);
  // Positive roll: the right axis dips (towards down0).
  c.right = std::cos(r) * right0 + std::sin(r) * down0;
  c.down = std::cos(r) * down0 - std::sin(r) * right0;

  c.xd.resize(c.width);
  c.yd.resize(c.height);
  for (int u = 0; u < c.width; ++u) c.xd[u] = (u - c.k.cx) / c.k.f_px;
  for (int v = 0; v < c.height; ++v) c.yd[v] = (v - c.k.cy) / c.k.f_px;
  const double x_ext = std::max(std::abs(c.xd.front()), std::abs(c.xd.back())) + 2.0 / c.k.f_px;
  const double y_ext = std::max(std::abs(c.yd.front()), std::abs(c.yd.back())) + 2.0 / c.k.f_px;
  c.rd2_max = (x_ext * x_ext + y_ext * y_ext) * 1.02;

  // Invert r_d = r_u (1 + k1 r_u^2 + k2 r_u^4) by Newton per table entry, stopping at a fold.
  c.undistort_scale.resize(kLutSize + 1);
  double ru = 0.0;
  bool folded = false;
  for (int i = 0; i <= kLutSize; ++i) {
    const double rd = std::sqrt(c.rd2_max * i / kLutSize);
    if (!folded) {
      double x = std::max(ru, rd * 0.5);
      for (int it = 0; it < 30; ++it) {
        const double x2 = x * x;
        const double g = x * (1.0 + c.k.k1 * x2 + c.k.k2 * x2 * x2) - rd;
        const double dg = 1.0 + 3.0 * c.k.k1 * x2 + 5.0 * c.k.k2 * x2 * x2;
        if (dg < 1e-3) {
          folded = true;
          break;
        }
        x -= g / dg;
        if (std::abs(g) < 1e-13) break;
      }
      if (!folded) ru = x;
    }
    c.undistort_scale[i] = rd > 0.0 ? ru / rd : 1.0;
  }
  c.ru_max = ru;
  c.lut_scale_ = kLutSize / c.rd2_max;
  return c;
}

}  // namespace icewatch::sim
