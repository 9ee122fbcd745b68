#include "measure/camera_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace icewatch::measure {

double InterpolateCurve(const Curve& curve, double x) {
  if (curve.empty()) throw std::invalid_argument("InterpolateCurve: empty curve");
  if (x <= curve.front().first) return curve.front().second;
  if (x >= curve.back().first) return curve.back().second;
  for (size_t i = 1; i < curve.size(); ++i) {
    const auto& [x1, y1] = curve[i];
    if (x <= x1) {
      const auto& [x0, y0] = curve[i - 1];
      const double t = (x - x0) / (x1 - x0);
      return y0 + t * (y1 - y0);
    }
  }
  return curve.back().second;
}

std::optional<double> InvertCurve(const Curve& curve, double y) {
  if (curve.empty()) return std::nullopt;
  if (curve.size() == 1) {
    return curve.front().second == y ? std::optional<double>(curve.front().first) : std::nullopt;
  }
  for (size_t i = 1; i < curve.size(); ++i) {
    const auto& [x0, y0] = curve[i - 1];
    const auto& [x1, y1] = curve[i];
    const double lo = std::min(y0, y1);
    const double hi = std::max(y0, y1);
    if (y >= lo && y <= hi) {
      if (y1 == y0) return x0;
      return x0 + (y - y0) / (y1 - y0) * (x1 - x0);
    }
  }
  return std::nullopt;
}

namespace {
void CheckCurve(const Curve& c, const char* name, bool need_monotonic) {
  if (c.empty()) throw std::invalid_argument(std::string("lens.") + name + ": empty curve");
  for (size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c[i].first) || !std::isfinite(c[i].second)) {
      throw std::invalid_argument(std::string("lens.") + name + "[" + std::to_string(i) +
                                  "]: not finite");
    }
    if (i > 0 && c[i].first <= c[i - 1].first) {
      throw std::invalid_argument(std::string("lens.") + name + "[" + std::to_string(i) +
                                  "]: zoom values must increase, got " +
                                  std::to_string(c[i].first));
    }
    if (need_monotonic && i > 0 && c[i].second <= c[i - 1].second) {
      throw std::invalid_argument(std::string("lens.") + name + "[" + std::to_string(i) +
                                  "]: focal length must increase with zoom, got " +
                                  std::to_string(c[i].second));
    }
    if (need_monotonic && c[i].second <= 0.0) {
      throw std::invalid_argument(std::string("lens.") + name + "[" + std::to_string(i) +
                                  "]: focal length must be > 0, got " +
                                  std::to_string(c[i].second));
    }
  }
}
}  // namespace

void LensDatasheet::Check() const {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("sensor: width and height must be > 0, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  if (!(pixel_um > 0.0) || !std::isfinite(pixel_um)) {
    throw std::invalid_argument("sensor.pixel_um: must be > 0, got " + std::to_string(pixel_um));
  }
  CheckCurve(zoom_curve_mm, "zoom_curve_mm", true);
  CheckCurve(k1, "k1", false);
  CheckCurve(k2, "k2", false);
}

bool Intrinsics::Contains(const Eigen::Vector2d& pixel, double margin_px) const {
  return pixel.x() >= -0.5 + margin_px && pixel.y() >= -0.5 + margin_px &&
         pixel.x() <= width - 0.5 - margin_px && pixel.y() <= height - 0.5 - margin_px;
}

Intrinsics IntrinsicsAtZoom(const LensDatasheet& lens, const LensCalibration& calib, double zoom) {
  const double z = std::clamp(zoom, 0.0, 1.0);
  const double pixel_mm = lens.pixel_um * 1e-3;
  Intrinsics intr;
  intr.width = lens.width;
  intr.height = lens.height;
  intr.fx = InterpolateCurve(lens.zoom_curve_mm, z) * calib.focal_scale / pixel_mm;
  intr.fy = intr.fx;
  intr.cx = (lens.width - 1) / 2.0 + calib.principal_offset_px.x();
  intr.cy = (lens.height - 1) / 2.0 + calib.principal_offset_px.y();
  intr.k1 = lens.k1.empty() ? 0.0 : InterpolateCurve(lens.k1, z);
  intr.k2 = lens.k2.empty() ? 0.0 : InterpolateCurve(lens.k2, z);
  return intr;
}

std::optional<double> ZoomForFocal(const LensDatasheet& lens, const LensCalibration& calib,
                                   double focal_mm) {
  if (!(calib.focal_scale > 0.0)) return std::nullopt;
  return InvertCurve(lens.zoom_curve_mm, focal_mm / calib.focal_scale);
}

Eigen::Vector2d Distort(const Intrinsics& intr, const Eigen::Vector2d& undistorted) {
  const double r2 = undistorted.squaredNorm();
  return undistorted * (1.0 + intr.k1 * r2 + intr.k2 * r2 * r2);
}

Eigen::Vector2d Undistort(const Intrinsics& intr, const Eigen::Vector2d& distorted) {
  if (intr.k1 == 0.0 && intr.k2 == 0.0) return distorted;
  // Solve x (1 + k1 r^2 + k2 r^4) = x_d along the radius: the model is radial, so only the
  // scalar radius needs inverting (Newton on f(r) = r (1 + k1 r^2 + k2 r^4) - r_d).
  const double rd = distorted.norm();
  if (rd == 0.0) return distorted;
  double r = rd;
  for (int i = 0; i < 50; ++i) {
    const double r2 = r * r;
    const double f = r * (1.0 + intr.k1 * r2 + intr.k2 * r2 * r2) - rd;
    const double df = 1.0 + 3.0 * intr.k1 * r2 + 5.0 * intr.k2 * r2 * r2;
    if (df <= 1e-6) break;  // past the model's turning point: keep the last good radius
    const double step = f / df;
    r -= step;
    if (std::abs(step) < 1e-15) break;
  }
  return distorted * (r / rd);
}

Eigen::Vector3d CamRayFromPixel(const Intrinsics& intr, const Eigen::Vector2d& pixel) {
  const Eigen::Vector2d distorted((pixel.x() - intr.cx) / intr.fx, (pixel.y() - intr.cy) / intr.fy);
  const Eigen::Vector2d xy = Undistort(intr, distorted);
  return Eigen::Vector3d(xy.x(), xy.y(), 1.0);
}

std::optional<Eigen::Vector2d> PixelFromCamPoint(const Intrinsics& intr,
                                                 const Eigen::Vector3d& point_in_cam) {
  if (!(point_in_cam.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d d = Distort(intr, point_in_cam.head<2>() / point_in_cam.z());
  return Eigen::Vector2d(intr.fx * d.x() + intr.cx, intr.fy * d.y() + intr.cy);
}

}  // namespace icewatch::measure
