#include "measure/stereo.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace icewatch::measure {

LawOfSinesResult LawOfSines(double baseline_m, double alpha_rad, double beta_rad,
                            double min_gamma_rad) {
  LawOfSinesResult r;
  if (!(baseline_m > 0.0)) {
    r.failure = "baseline must be > 0, got " + std::to_string(baseline_m);
    return r;
  }
  if (!(alpha_rad > 0.0) || !(beta_rad > 0.0)) {
    r.failure = "interior angles must be > 0 (a ray along or behind the baseline)";
    return r;
  }
  r.gamma_rad = std::numbers::pi - alpha_rad - beta_rad;
  if (!(r.gamma_rad > min_gamma_rad)) {
    r.failure = "rays do not meet in front of both cameras (alpha + beta >= 180 deg)";
    return r;
  }
  const double sg = std::sin(r.gamma_rad);
  r.range_from_first_m = baseline_m * std::sin(beta_rad) / sg;
  r.range_from_second_m = baseline_m * std::sin(alpha_rad) / sg;
  r.ok = true;
  return r;
}

Eigen::Vector2d GroundRay::Direction() const {
  return Eigen::Vector2d(std::sin(azimuth_rad), std::cos(azimuth_rad));
}

void IntersectOptions::Check() const {
  if (!(min_gamma_rad >= 0.0)) throw std::invalid_argument("IntersectOptions.min_gamma_rad < 0");
  if (!(min_range_m >= 0.0)) throw std::invalid_argument("IntersectOptions.min_range_m < 0");
}

namespace {
double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}
}  // namespace

RayIntersection IntersectGroundRays(const std::vector<GroundRay>& rays,
                                    const IntersectOptions& options) {
  options.Check();
  RayIntersection out;
  if (rays.size() < 2) {
    out.failure = "need at least two rays, got " + std::to_string(rays.size());
    return out;
  }
  // The smallest pairwise angle decides degeneracy (|sin| folds 180-deg pairs onto 0).
  double min_sin = 1.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    for (size_t j = i + 1; j < rays.size(); ++j) {
      min_sin = std::min(min_sin, std::abs(Cross(rays[i].Direction(), rays[j].Direction())));
    }
  }
  out.gamma_rad = std::asin(std::min(1.0, min_sin));
  if (rays.size() == 2 && out.gamma_rad < options.min_gamma_rad) {
    out.failure = "rays are parallel (intersection angle below " +
                  std::to_string(options.min_gamma_rad * 180.0 / std::numbers::pi) + " deg)";
    return out;
  }
  std::vector<double> weights(rays.size(), 1.0);
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    info.setZero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < rays.size(); ++i) {
      const Eigen::Vector2d d = rays[i].Direction();
      const Eigen::Vector2d n(-d.y(), d.x());
      const Eigen::Matrix2d nnt = n * n.transpose();
      info += weights[i] * nnt;
      rhs += weights[i] * nnt * rays[i].origin_en;
    }
    Eigen::FullPivLU<Eigen::Matrix2d> lu(info);
    if (!lu.isInvertible() || std::abs(info.determinant()) < 1e-300) {
      out.failure = "rays do not constrain a point (parallel)";
      return out;
    }
    out.point_en = lu.solve(rhs);
    out.ranges_m.assign(rays.size(), 0.0);
    for (size_t i = 0; i < rays.size(); ++i) {
      out.ranges_m[i] = (out.point_en - rays[i].origin_en).dot(rays[i].Direction());
      if (!(out.ranges_m[i] > options.min_range_m)) {
        out.failure = "rays meet behind camera " + std::to_string(i) + " (range " +
                      std::to_string(out.ranges_m[i]) + " m)";
        return out;
      }
      // Perpendicular std of ray i at the fix: r_i sigma_i.
      const double s = rays[i].sigma_rad > 0.0 ? out.ranges_m[i] * rays[i].sigma_rad : 1.0;
      weights[i] = 1.0 / (s * s);
    }
  }
  // Covariance with the final weights (information matrix of the perpendicular offsets).
  bool any_sigma = false;
  for (const auto& r : rays) any_sigma = any_sigma || r.sigma_rad > 0.0;
  info.setZero();
  for (size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector2d d = rays[i].Direction();
    const Eigen::Vector2d n(-d.y(), d.x());
    info += weights[i] * n * n.transpose();
  }
  out.covariance = any_sigma ? Eigen::Matrix2d(info.inverse()) : Eigen::Matrix2d::Zero();
  out.drms_m = std::sqrt(std::max(0.0, out.covariance.trace()));
  out.ok = true;
  return out;
}

double DrmsBound(double range_a_m, double sigma_a_rad, double range_b_m, double sigma_b_rad,
                 double gamma_rad) {
  const double s = std::abs(std::sin(gamma_rad));
  if (s <= 0.0) return std::numeric_limits<double>::infinity();
  return std::sqrt(range_a_m * range_a_m * sigma_a_rad * sigma_a_rad +
                   range_b_m * range_b_m * sigma_b_rad * sigma_b_rad) /
         s;
}

double LateralPrecision(double range_m, double sigma_bearing_rad, double sigma_col_px, double fx) {
  const double col = sigma_col_px / fx;
  return range_m * std::sqrt(sigma_bearing_rad * sigma_bearing_rad + col * col);
}

double RadialPrecision(double range_m, double height_m, double sigma_depression_rad, double fy,
                       double sigma_row_px, double sigma_height_m) {
  const double r2h = range_m * range_m / height_m;
  const double a = r2h * sigma_depression_rad;
  const double b = r2h / fy * sigma_row_px;
  const double c = range_m * sigma_height_m / height_m;
  return std::sqrt(a * a + b * b + c * c);
}

double EdgeNormalPrecision(const Eigen::Vector2d& edge_normal, const std::vector<EdgeView>& views) {
  const Eigen::Vector2d n = edge_normal.normalized();
  double info = 0.0;
  for (const auto& v : views) {
    const Eigen::Vector2d u = v.line_of_sight.normalized();
    const Eigen::Vector2d nc(-u.y(), u.x());
    const double a = n.dot(nc), b = n.dot(u);
    if (v.sigma_lateral_m > 0.0) info += a * a / (v.sigma_lateral_m * v.sigma_lateral_m);
    if (v.sigma_radial_m > 0.0) info += b * b / (v.sigma_radial_m * v.sigma_radial_m);
  }
  if (!(info > 0.0)) return std::numeric_limits<double>::infinity();
  return 1.0 / std::sqrt(info);
}

}  // namespace icewatch::measure
