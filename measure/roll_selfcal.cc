#include "measure/roll_selfcal.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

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
  if (!(drift_deg >= 0.0) || !std::isfinite(drift_deg)) {
    throw std::invalid_argument("RollSelfCalOptions.drift_deg: must be >= 0, got " +
                                std::to_string(drift_deg));
  }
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
  if (rounds < 1 || rounds > 20) {
    throw std::invalid_argument("RollSelfCalOptions.rounds: must be in 1..20, got " +
                                std::to_string(rounds));
  }
  if (!(step > 0.0 && step <= 1.0)) {
    throw std::invalid_argument("RollSelfCalOptions.step: must be in (0, 1], got " +
                                std::to_string(step));
  }
}

namespace {

struct Anchor {
  double x = 0.0;  // normalised undistorted image column of A's pixel
  double y = 0.0;  // normalised undistorted image row
  double d = 0.0;  // depression correction implied by the stereo range (rad)
  double w = 1.0;  // 1 / variance of d (rad^-2)
  bool kept = true;
};

// One view's stereo anchors; other: the station's other camera (the anchors' camera B).
// The weight is the inverse variance of d from B's bearing noise: the stereo range is
// sigma_rs = r_B sigma_B / sin(gamma) along A's ray and d = atan(H / r) moves by
// H sigma_rs / (r^2 + H^2). Far anchors and grazing intersections count little.
std::vector<Anchor> AnchorsOf(const StationCameraResult& c, const StationCameraResult& other,
                              const ViewErrorModel& error_b, double surface_up_m) {
  std::vector<Anchor> out;
  const double h = c.view.center_in_enu.z() - surface_up_m;
  if (!(h > 0.0)) return out;
  const Intrinsics& in = c.view.intrinsics;
  const double sigma_b =
      std::hypot(DegToRad(error_b.bearing_deg), error_b.col_px / other.view.intrinsics.fx);
  const Eigen::Vector2d foot_b = other.view.center_in_enu.head<2>();
  for (const auto& line : c.triangulated.polylines) {
    for (const auto& p : line) {
      if (p.source != EdgePointSource::kStereo || !(p.stereo_range_m > 0.0) ||
          !(p.mono_range_m > 0.0)) {
        continue;
      }
      const Eigen::Vector2d xy =
          Undistort(in, {(p.pixel_a.x() - in.cx) / in.fx, (p.pixel_a.y() - in.cy) / in.fy});
      const double r = p.stereo_range_m;
      const double sin_gamma = std::max(std::sin(DegToRad(p.gamma_deg)), 0.05);
      const double sigma_rs = std::max((p.point_en - foot_b).norm() * sigma_b / sin_gamma, 1e-3);
      const double sigma_d = std::max(h * sigma_rs / (r * r + h * h), 1e-7);
      out.push_back({xy.x(), xy.y(), std::atan2(h, r) - std::atan2(h, p.mono_range_m),
                     1.0 / (sigma_d * sigma_d)});
    }
  }
  return out;
}

struct SlopeFit {
  Eigen::Vector2d slope = Eigen::Vector2d::Zero();  // d per unit x, per unit y
  Eigen::Vector2d std_error = Eigen::Vector2d::Zero();
  int anchors = 0, views = 0;
  bool ok = false;
};

// d = a_v + slope . (x, y), one intercept per view, weighted, over the kept anchors; solve_y
// false fits the x slope alone. The standard error is cluster-robust over views: the anchors of
// one view share that view's errors (B's pointing, the segmentation), so they are not
// independent samples.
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
    double sw = 0.0;
    for (const Anchor& a : views[v]) {
      if (!a.kept) continue;
      mxy[v] += a.w * Eigen::Vector2d(a.x, a.y);
      md[v] += a.w * a.d;
      sw += a.w;
      ++n;
    }
    if (n < min_view_anchors || !(sw > 0.0)) continue;
    used[v] = true;
    mxy[v] /= sw;
    md[v] /= sw;
    for (const Anchor& a : views[v]) {
      if (!a.kept) continue;
      const Eigen::Vector2d q = centred(a, v);
      ata += a.w * q * q.transpose();
      atb += a.w * q * (a.d - md[v]);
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
  Eigen::Matrix2d meat = Eigen::Matrix2d::Zero();
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!used[v]) continue;
    Eigen::Vector2d score = Eigen::Vector2d::Zero();
    for (const Anchor& a : views[v]) {
      if (!a.kept) continue;
      const Eigen::Vector2d q = centred(a, v);
      score += a.w * q * ((a.d - md[v]) - f.slope.dot(q));
    }
    meat += score * score.transpose();
  }
  const double small_sample = f.views > 1 ? static_cast<double>(f.views) / (f.views - 1) : 1e6;
  const Eigen::Matrix2d cov = small_sample * inv * meat * inv;
  f.std_error = Eigen::Vector2d(std::sqrt(std::max(cov(0, 0), 0.0)),
                                solve_y ? std::sqrt(std::max(cov(1, 1), 0.0)) : 0.0);
  f.ok = true;
  return f;
}

// Drops anchors further than trim_sigmas robust sigmas from the fit (per-view intercepts
// re-estimated as medians; residuals in units of each anchor's sigma), then refits.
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
    for (std::size_t i = 0; i < r.size(); ++i) {
      r[i] = (r[i] - med) * std::sqrt((*views)[v][i].w);  // in sigmas of the anchor
      all.push_back(std::abs(r[i]));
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

namespace {

// Views with an absolute pose (fitted to the shoreline, directly or through their keyframe) have
// their own roll already: neither fitted nor corrected.
void AddRoll(int camera, double delta_rad, std::vector<StationResult>* stations) {
  for (StationResult& st : *stations) {
    for (StationCameraResult& c : st.cameras) {
      if (c.camera == camera && c.absolute_depression_sigma_deg <= 0.0) {
        c.view.angles.roll_rad += delta_rad;
      }
    }
  }
}

}  // namespace

int ApplyLearntRoll(const std::vector<PipelineCamera>& cameras, double surface_up_m,
                    const StationPipelineOptions& station_options, const RollSelfCalState& state,
                    std::vector<StationResult>* stations) {
  station_options.Check();
  int changed = 0;
  for (std::size_t k = 0; k < cameras.size() && k < state.cameras.size(); ++k) {
    const RollSelfCalState::Camera& s = state.cameras[k];
    if (!s.known || s.roll_correction_deg == 0.0) continue;
    AddRoll(static_cast<int>(k), DegToRad(s.roll_correction_deg), stations);
    ++changed;
  }
  if (changed > 0) {
    for (StationResult& st : *stations) {
      CorrectDepressionFromStereo(cameras, surface_up_m, station_options, &st);
    }
  }
  return changed;
}

std::vector<RollFit> SelfCalibrateRoll(const std::vector<PipelineCamera>& cameras,
                                       double surface_up_m,
                                       const StationPipelineOptions& station_options,
                                       const RollSelfCalOptions& options,
                                       std::vector<StationResult>* stations,
                                       RollSelfCalState* state) {
  options.Check();
  station_options.Check();
  const std::size_t n_cams = cameras.size();
  std::vector<RollFit> fits(n_cams);
  for (std::size_t k = 0; k < n_cams; ++k) fits[k].camera = static_cast<int>(k);
  if (state != nullptr) state->cameras.resize(n_cams);
  auto rerun_stereo = [&] {
    for (StationResult& st : *stations) {
      CorrectDepressionFromStereo(cameras, surface_up_m, station_options, &st);
    }
  };
  const double max_total = DegToRad(options.max_correction_deg);
  std::vector<double> total(n_cams, 0.0), focal_total(n_cams, 0.0);
  // 1. The roll learnt in earlier patrols, so this patrol's fit measures what is left.
  bool any_prior = false;
  for (std::size_t k = 0; k < n_cams && state != nullptr; ++k) {
    const RollSelfCalState::Camera& s = state->cameras[k];
    if (!s.known) continue;
    total[k] = DegToRad(s.roll_correction_deg);
    fits[k].prior_deg = s.roll_correction_deg;
    AddRoll(static_cast<int>(k), total[k], stations);
    any_prior = true;
  }
  if (any_prior) rerun_stereo();
  // 2. This patrol's fit: fit, correct, re-run the stereo stage.
  std::vector<double> measured_se(n_cams, -1.0);  // rad, of the first accepted fit; < 0: none
  for (int round = 0; round < options.rounds; ++round) {
    bool changed = false;
    for (std::size_t k = 0; k < n_cams; ++k) {
      std::vector<std::vector<Anchor>> views;
      for (const StationResult& st : *stations) {
        for (std::size_t j = 0; j < st.cameras.size() && st.cameras.size() >= 2; ++j) {
          const StationCameraResult& c = st.cameras[j];
          const StationCameraResult& other = st.cameras[(j + 1) % st.cameras.size()];
          if (c.camera != static_cast<int>(k) || c.absolute_depression_sigma_deg > 0.0) continue;
          views.push_back(AnchorsOf(c, other, cameras[other.camera].error, surface_up_m));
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
      if (measured_se[k] < 0.0) measured_se[k] = f.std_error.x();
      const double step = options.step * f.slope.x();
      total[k] += step;
      AddRoll(static_cast<int>(k), step, stations);
      if (focal) {
        focal_total[k] += f.slope.y();
        for (StationResult& st : *stations) {
          for (StationCameraResult& c : st.cameras) {
            if (c.camera != static_cast<int>(k)) continue;
            c.view.intrinsics.fx /= 1.0 + f.slope.y();
            c.view.intrinsics.fy /= 1.0 + f.slope.y();
          }
        }
      }
      out.measured = true;
      out.focal_applied = out.focal_applied || focal;
      out.focal_factor = 1.0 / (1.0 + focal_total[k]);
      changed = true;
    }
    if (!changed) break;
    rerun_stereo();
  }
  // 3. This patrol's roll combined with the earlier ones by their variances (with a little
  // process noise: the mount may settle over a winter).
  bool moved = false;
  for (std::size_t k = 0; k < n_cams && state != nullptr; ++k) {
    RollSelfCalState::Camera& s = state->cameras[k];
    if (measured_se[k] < 0.0) continue;
    const double m = RadToDeg(total[k]);
    const double r = std::pow(std::max(RadToDeg(measured_se[k]), 1e-4), 2);
    if (!s.known) {
      s.known = true;
      s.roll_correction_deg = m;
      s.variance_deg2 = r;
    } else {
      const double p = s.variance_deg2 + options.drift_deg * options.drift_deg;
      s.roll_correction_deg = (s.roll_correction_deg / p + m / r) / (1.0 / p + 1.0 / r);
      s.variance_deg2 = 1.0 / (1.0 / p + 1.0 / r);
    }
    ++s.patrols;
    const double delta = DegToRad(s.roll_correction_deg) - total[k];
    if (std::abs(delta) > 1e-9) {
      AddRoll(static_cast<int>(k), delta, stations);
      total[k] += delta;
      moved = true;
    }
  }
  if (moved) rerun_stereo();
  for (std::size_t k = 0; k < n_cams; ++k) {
    fits[k].roll_correction_deg = RadToDeg(total[k]);
    fits[k].applied = total[k] != 0.0;
  }
  return fits;
}

}  // namespace icewatch::measure
