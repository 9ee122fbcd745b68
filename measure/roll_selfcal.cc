#include "measure/roll_selfcal.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

namespace icewatch::measure {

void RollSelfCalOptions::Check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("RollSelfCalOptions.") + name +
                                  ": must be > 0, got " + std::to_string(v));
    }
  };
  positive(max_correction_deg, "max_correction_deg");
  positive(max_std_error_deg, "max_std_error_deg");
  positive(trim_sigmas, "trim_sigmas");
  positive(max_focal_correction, "max_focal_correction");
  positive(max_focal_std_error, "max_focal_std_error");
  if (min_anchors < 2) {
    throw std::invalid_argument("RollSelfCalOptions.min_anchors: must be >= 2, got " +
                                std::to_string(min_anchors));
  }
  if (min_views < 1) {
    throw std::invalid_argument("RollSelfCalOptions.min_views: must be >= 1, got " +
                                std::to_string(min_views));
  }
  if (min_view_anchors < 2) {
    throw std::invalid_argument("RollSelfCalOptions.min_view_anchors: must be >= 2, got " +
                                std::to_string(min_view_anchors));
  }
  if (rounds < 1 || rounds > 10) {
    throw std::invalid_argument("RollSelfCalOptions.rounds: must be in 1..10, got " +
                                std::to_string(rounds));
  }
}

namespace {

struct Anchor {
  double x = 0.0;  // normalised undistorted image column of A's pixel
  double y = 0.0;  // normalised undistorted image row
  double d = 0.0;  // depression correction implied by the stereo range (rad)
  bool kept = true;
};

// One view's stereo anchors.
std::vector<Anchor> AnchorsOf(const StationCameraResult& c, double surface_up_m) {
  std::vector<Anchor> out;
  const double h = c.view.center_in_enu.z() - surface_up_m;
  if (!(h > 0.0)) return out;
  const Intrinsics& in = c.view.intrinsics;
  for (const auto& line : c.triangulated.polylines) {
    for (const auto& p : line) {
      if (p.source != EdgePointSource::kStereo || !(p.stereo_range_m > 0.0) ||
          !(p.mono_range_m > 0.0)) {
        continue;
      }
      const Eigen::Vector2d xy = Undistort(
          in, {(p.pixel_a.x() - in.cx) / in.fx, (p.pixel_a.y() - in.cy) / in.fy});
      out.push_back(
          {xy.x(), xy.y(), std::atan2(h, p.stereo_range_m) - std::atan2(h, p.mono_range_m)});
    }
  }
  return out;
}

struct SlopeFit {
  Eigen::Vector2d slope = Eigen::Vector2d::Zero();      // d per unit x, per unit y
  Eigen::Vector2d std_error = Eigen::Vector2d::Zero();
  int anchors = 0, views = 0;
  bool ok = false;
};

// d = a_v + slope . (x, y), one intercept per view, over the kept anchors; solve_y false fits
// the x slope alone.
SlopeFit FitSlope(const std::vector<std::vector<Anchor>>& views, int min_view_anchors,
                  bool solve_y) {
  SlopeFit f;
  Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
  Eigen::Vector2d atb = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> mxy(views.size(), Eigen::Vector2d::Zero());
  std::vector<double> md(views.size(), 0.0);
  std::vector<bool> used(views.size(), false);
  auto centred = [&](const Anchor& a, std::size_t v) {
    Eigen::Vector2d q(a.x - mxy[v].x(), a.y - mxy[v].y());
    if (!solve_y) q.y() = 0.0;
    return q;
  };
  for (std::size_t v = 0; v < views.size(); ++v) {
    int n = 0;
    for (const Anchor& a : views[v]) {
      if (!a.kept) continue;
      mxy[v] += Eigen::Vector2d(a.x, a.y);
      md[v] += a.d;
      ++n;
    }
    if (n < min_view_anchors) continue;
    used[v] = true;
    mxy[v] /= n;
    md[v] /= n;
    for (const Anchor& a : views[v]) {
      if (!a.kept) continue;
      const Eigen::Vector2d q = centred(a, v);
      ata += q * q.transpose();
      atb += q * (a.d - md[v]);
    }
    f.anchors += n;
    ++f.views;
  }
  if (!solve_y) ata(1, 1) = 1.0;  // y slope pinned at zero
  if (f.views == 0 || !(ata.determinant() > 1e-12 * std::max(ata.trace() * ata.trace(), 1e-30))) {
    return f;
  }
  const Eigen::Matrix2d inv = ata.inverse();
  f.slope = inv * atb;
  double ss = 0.0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!used[v]) continue;
    for (const Anchor& a : views[v]) {
      if (!a.kept) continue;
      const double e = (a.d - md[v]) - f.slope.dot(centred(a, v));
      ss += e * e;
    }
  }
  const int dof = std::max(f.anchors - f.views - (solve_y ? 2 : 1), 1);
  const double s2 = ss / dof;
  f.std_error = Eigen::Vector2d(std::sqrt(s2 * inv(0, 0)), solve_y ? std::sqrt(s2 * inv(1, 1)) : 0);
  f.ok = true;
  return f;
}

// Drops anchors further than trim_sigmas robust sigmas from the fit (per-view intercepts
// re-estimated as medians), then refits.
SlopeFit RobustSlope(std::vector<std::vector<Anchor>>* views, const RollSelfCalOptions& options) {
  SlopeFit f = FitSlope(*views, options.min_view_anchors, options.solve_focal);
  if (!f.ok) return f;
  std::vector<double> all;
  std::vector<std::vector<double>> res(views->size());
  for (std::size_t v = 0; v < views->size(); ++v) {
    std::vector<double> r;
    for (const Anchor& a : (*views)[v]) r.push_back(a.d - f.slope.dot(Eigen::Vector2d(a.x, a.y)));
    if (r.empty()) continue;
    std::vector<double> sorted = r;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double med = sorted[sorted.size() / 2];
    for (double& e : r) {
      e -= med;
      all.push_back(std::abs(e));
    }
    res[v] = std::move(r);
  }
  if (all.empty()) return f;
  std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
  const double sigma = std::max(1.4826 * all[all.size() / 2], 1e-9);
  for (std::size_t v = 0; v < views->size(); ++v) {
    for (std::size_t i = 0; i < res[v].size(); ++i) {
      (*views)[v][i].kept = std::abs(res[v][i]) <= options.trim_sigmas * sigma;
    }
  }
  return FitSlope(*views, options.min_view_anchors, options.solve_focal);
}

}  // namespace

std::vector<RollFit> SelfCalibrateRoll(const std::vector<PipelineCamera>& cameras,
                                       double surface_up_m,
                                       const StationPipelineOptions& station_options,
                                       const RollSelfCalOptions& options,
                                       std::vector<StationResult>* stations) {
  options.Check();
  station_options.Check();
  std::vector<RollFit> fits(cameras.size());
  for (std::size_t k = 0; k < cameras.size(); ++k) fits[k].camera = static_cast<int>(k);
  const double max_total = DegToRad(options.max_correction_deg);
  std::vector<double> total(cameras.size(), 0.0), focal_total(cameras.size(), 0.0);
  for (int round = 0; round < options.rounds; ++round) {
    bool changed = false;
    for (std::size_t k = 0; k < cameras.size(); ++k) {
      std::vector<std::vector<Anchor>> views;
      for (const StationResult& st : *stations) {
        for (const StationCameraResult& c : st.cameras) {
          if (c.camera == static_cast<int>(k)) views.push_back(AnchorsOf(c, surface_up_m));
        }
      }
      const SlopeFit f = RobustSlope(&views, options);
      RollFit& out = fits[k];
      out.anchors = f.anchors;
      out.views = f.views;
      out.std_error_deg = RadToDeg(f.std_error.x());
      out.focal_std_error = f.std_error.y();
      // d = true - modelled depression at (x, y): a roll error r of the model gives -r x, a
      // focal length too long by the factor (1 + e) gives about e y (the row's angle shrinks).
      if (!f.ok || f.anchors < options.min_anchors || f.views < options.min_views ||
          out.std_error_deg > options.max_std_error_deg ||
          std::abs(total[k] + f.slope.x()) > max_total) {
        continue;
      }
      const bool focal = options.solve_focal && f.std_error.y() <= options.max_focal_std_error &&
                         std::abs(focal_total[k] + f.slope.y()) <= options.max_focal_correction;
      total[k] += f.slope.x();
      if (focal) focal_total[k] += f.slope.y();
      out.applied = true;
      out.roll_correction_deg = RadToDeg(total[k]);
      out.focal_applied = out.focal_applied || focal;
      out.focal_factor = 1.0 / (1.0 + focal_total[k]);
      for (StationResult& st : *stations) {
        for (StationCameraResult& c : st.cameras) {
          if (c.camera != static_cast<int>(k)) continue;
          c.view.angles.roll_rad += f.slope.x();
          if (focal) {
            c.view.intrinsics.fx /= 1.0 + f.slope.y();
            c.view.intrinsics.fy /= 1.0 + f.slope.y();
          }
        }
      }
      changed = true;
    }
    if (!changed) break;
    for (StationResult& st : *stations) {
      CorrectDepressionFromStereo(cameras, surface_up_m, station_options, &st);
    }
  }
  return fits;
}

}  // namespace icewatch::measure
