#include "measure/calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace icewatch::measure {

namespace {

constexpr int kPanZero = 0, kTiltOffset = 1, kRoll = 2, kCx = 3, kCy = 4, kK1 = 5, kFocal0 = 6;

std::string Num(double v) { return std::to_string(v); }

// Full parameter vector (angles in radians) -> calibration for one zoom group. Layout: the
// seven core entries, one focal scale per zoom group, then (if solved) 3 per GCP (its ENU
// correction), then 2 per frame (its pointing error).
struct Model {
  Eigen::Vector3d center;
  const LensDatasheet* lens;
  std::vector<double> group_zoom;  // representative zoom per focal group
  // Index of the first per-frame pointing parameter (pan, tilt per frame), -1 if none.
  int frame0 = -1;
  // Index of the first GCP correction (east, north, up per GCP), -1 if none.
  int gcp0 = -1;
  // Index of the first zoom correction (one per distinct reported zoom), -1 if none.
  int zoom0 = -1;

  int GroupOf(double zoom) const {
    int best = 0;
    for (std::size_t g = 1; g < group_zoom.size(); ++g) {
      if (std::abs(group_zoom[g] - zoom) < std::abs(group_zoom[best] - zoom)) {
        best = static_cast<int>(g);
      }
    }
    return best;
  }

  // Predicted pixel, or nullopt if behind the camera.
  // frame: the observation's frame slot (for the per-frame pointing), ignored without them;
  // gcp: its GCP slot (for the position correction), ignored without them.
  // zoom: its reported-zoom slot (for the zoom correction), ignored without them.
  std::optional<Eigen::Vector2d> Predict(const Eigen::VectorXd& p, const GcpObservation& o,
                                         int frame = -1, int gcp = -1, int zoom = -1) const {
    CameraView view;
    view.center_in_enu = center;
    const bool pointing = frame0 >= 0 && frame >= 0;
    view.angles.azimuth_rad =
        p[kPanZero] + DegToRad(o.pan_deg) + (pointing ? p[frame0 + 2 * frame] : 0.0);
    view.angles.depression_rad =
        DegToRad(o.tilt_deg) + p[kTiltOffset] + (pointing ? p[frame0 + 2 * frame + 1] : 0.0);
    view.angles.roll_rad = p[kRoll];
    LensCalibration lc;
    lc.principal_offset_px = Eigen::Vector2d(p[kCx], p[kCy]);
    lc.focal_scale = p[kFocal0 + GroupOf(o.zoom)];
    const double true_zoom = o.zoom + (zoom0 >= 0 && zoom >= 0 ? p[zoom0 + zoom] : 0.0);
    view.intrinsics = IntrinsicsAtZoom(*lens, lc, true_zoom);
    view.intrinsics.k1 += p[kK1];
    Eigen::Vector3d point = o.gcp_in_enu;
    if (gcp0 >= 0 && gcp >= 0) point += p.segment<3>(gcp0 + 3 * gcp);
    const Projection pr = PixelFromEnuPoint(view, point);
    if (pr.status == ProjectStatus::kBehindCamera) return std::nullopt;
    return pr.pixel;
  }
};

}  // namespace

void CalibrationOptions::Check() const {
  if (max_iterations < 1) {
    throw std::invalid_argument("CalibrationOptions.max_iterations: must be >= 1, got " +
                                std::to_string(max_iterations));
  }
  if (!(zoom_group_tolerance >= 0.0)) {
    throw std::invalid_argument("CalibrationOptions.zoom_group_tolerance: must be >= 0, got " +
                                Num(zoom_group_tolerance));
  }
  if (!(pixel_sigma_px > 0.0)) {
    throw std::invalid_argument("CalibrationOptions.pixel_sigma_px: must be > 0, got " +
                                Num(pixel_sigma_px));
  }
  if (!(frame_pointing_sigma_deg >= 0.0)) {
    throw std::invalid_argument("CalibrationOptions.frame_pointing_sigma_deg: must be >= 0, got " +
                                Num(frame_pointing_sigma_deg));
  }
  if (!(principal_prior_sigma_px > 0.0)) {
    throw std::invalid_argument("CalibrationOptions.principal_prior_sigma_px: must be > 0, got " +
                                Num(principal_prior_sigma_px));
  }
  if (!(focal_prior_sigma > 0.0)) {
    throw std::invalid_argument("CalibrationOptions.focal_prior_sigma: must be > 0, got " +
                                Num(focal_prior_sigma));
  }
  if (!(k1_max_se_share > 0.0 && k1_max_se_share <= 1.0)) {
    throw std::invalid_argument("CalibrationOptions.k1_max_se_share: must be in (0, 1], got " +
                                Num(k1_max_se_share));
  }
  if (!(k1_prior_sigma >= 0.0 && k1_prior_sigma <= 0.5)) {
    throw std::invalid_argument("CalibrationOptions.k1_prior_sigma: must be in [0, 0.5] (0: k1 "
                                "fixed at the datasheet), got " + Num(k1_prior_sigma));
  }
  if (!(gcp_horizontal_sigma_m >= 0.0 && gcp_horizontal_sigma_m <= 1.0)) {
    throw std::invalid_argument("CalibrationOptions.gcp_horizontal_sigma_m: must be in [0, 1] m "
                                "(0: fixed), got " + Num(gcp_horizontal_sigma_m));
  }
  if (!(zoom_report_sigma >= 0.0 && zoom_report_sigma <= 0.05)) {
    throw std::invalid_argument("CalibrationOptions.zoom_report_sigma: must be in [0, 0.05] "
                                "(0: reported zoom exact), got " + Num(zoom_report_sigma));
  }
  if (!(gcp_vertical_sigma_m >= 0.0 && gcp_vertical_sigma_m <= 1.0)) {
    throw std::invalid_argument("CalibrationOptions.gcp_vertical_sigma_m: must be in [0, 1] m "
                                "(0: fixed), got " + Num(gcp_vertical_sigma_m));
  }
}

LensCalibration CameraCalibration::LensAt(double zoom) const {
  LensCalibration lc;
  lc.principal_offset_px = principal_offset_px;
  lc.focal_scale = focal_scale_by_zoom.empty() ? 1.0 : InterpolateCurve(focal_scale_by_zoom, zoom);
  return lc;
}

double CameraCalibration::StdError(const std::string& name) const {
  for (std::size_t i = 0; i < parameter_names.size(); ++i) {
    if (parameter_names[i] == name) return std_errors[i];
  }
  return std::numeric_limits<double>::quiet_NaN();
}

CameraView ViewFromCalibration(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                               const CameraCalibration& calibration, double pan_deg,
                               double tilt_deg, double zoom) {
  CameraView view;
  view.center_in_enu = center_in_enu;
  view.angles = ViewAnglesFromPtz(calibration.mount, pan_deg, tilt_deg);
  view.intrinsics = IntrinsicsAtZoom(lens, calibration.LensAt(zoom), zoom);
  view.intrinsics.k1 += calibration.k1_offset;
  return view;
}

Projection PredictPixel(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                        const CameraCalibration& calibration, double pan_deg, double tilt_deg,
                        double zoom, const Eigen::Vector3d& point_in_enu) {
  return PixelFromEnuPoint(
      ViewFromCalibration(center_in_enu, lens, calibration, pan_deg, tilt_deg, zoom),
      point_in_enu);
}

namespace {

// The LM solve of CalibrateCamera with the options as given (k1 solved if its prior is > 0).
CameraCalibration SolveCalibration(const Eigen::Vector3d& center_in_enu,
                                   const LensDatasheet& lens,
                                   const std::vector<GcpObservation>& obs,
                                   const CalibrationOptions& options) {
  if (obs.size() < 3) {
    throw std::invalid_argument("CalibrateCamera: needs at least 3 GCP observations, got " +
                                std::to_string(obs.size()));
  }
  Model model{center_in_enu, &lens, {}};
  // Zoom groups: sorted zooms split where the gap exceeds the tolerance.
  std::vector<double> zooms;
  for (const auto& o : obs) {
    if (!std::isfinite(o.zoom) || o.zoom < 0.0 || o.zoom > 1.0) {
      throw std::invalid_argument("CalibrateCamera: observation of " + o.gcp_id +
                                  ": zoom must be in [0, 1], got " + Num(o.zoom));
    }
    zooms.push_back(o.zoom);
  }
  std::sort(zooms.begin(), zooms.end());
  {
    double sum = zooms[0];
    int n = 1;
    for (std::size_t i = 1; i <= zooms.size(); ++i) {
      if (i == zooms.size() || zooms[i] - zooms[i - 1] > options.zoom_group_tolerance) {
        model.group_zoom.push_back(sum / n);
        if (i < zooms.size()) {
          sum = zooms[i];
          n = 1;
        }
      } else {
        sum += zooms[i];
        ++n;
      }
    }
  }
  const int n_groups = static_cast<int>(model.group_zoom.size());
  // Frame slots: one per distinct frame index, one per observation without one.
  std::vector<int> slot(obs.size(), -1);
  int n_frames = 0;
  if (options.frame_pointing_sigma_deg > 0.0) {
    std::map<int, int> by_index;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (obs[i].frame < 0) {
        slot[i] = n_frames++;
      } else {
        auto [it, inserted] = by_index.emplace(obs[i].frame, n_frames);
        if (inserted) ++n_frames;
        slot[i] = it->second;
      }
    }
  }
  // GCP slots: one per gcp_id, if any position axis is solved.
  const bool solve_gcps =
      options.gcp_horizontal_sigma_m > 0.0 || options.gcp_vertical_sigma_m > 0.0;
  std::vector<int> gcp_slot(obs.size(), -1);
  std::vector<std::string> gcp_ids;
  if (solve_gcps) {
    std::map<std::string, int> by_id;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      auto [it, inserted] = by_id.emplace(obs[i].gcp_id, static_cast<int>(gcp_ids.size()));
      if (inserted) {
        gcp_ids.push_back(obs[i].gcp_id);
      } else {
        const GcpObservation& first = *std::find_if(
            obs.begin(), obs.end(), [&](const GcpObservation& o) { return o.gcp_id == it->first; });
        if ((first.gcp_in_enu - obs[i].gcp_in_enu).norm() > 1e-3) {
          throw std::invalid_argument("CalibrateCamera: observation " + std::to_string(i) +
                                      " of GCP " + obs[i].gcp_id +
                                      ": gcp_in_enu differs from an earlier observation of it "
                                      "(one position per GCP is solved)");
        }
      }
      gcp_slot[i] = it->second;
    }
    model.gcp0 = kFocal0 + n_groups;
  }
  const int n_gcps = static_cast<int>(gcp_ids.size());
  // Zoom slots: one per distinct reported zoom.
  std::vector<int> zoom_slot(obs.size(), -1);
  int n_zooms = 0;
  if (options.zoom_report_sigma > 0.0) {
    std::map<double, int> by_zoom;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      auto [it, inserted] = by_zoom.emplace(obs[i].zoom, n_zooms);
      if (inserted) ++n_zooms;
      zoom_slot[i] = it->second;
    }
    model.zoom0 = kFocal0 + n_groups + 3 * n_gcps;
  }
  if (n_frames > 0) model.frame0 = kFocal0 + n_groups + 3 * n_gcps + n_zooms;
  const int n_params = kFocal0 + n_groups + 3 * n_gcps + n_zooms + 2 * n_frames;
  Eigen::VectorXd p = Eigen::VectorXd::Zero(n_params);
  p[kPanZero] = DegToRad(options.initial_mount.pan_zero_azimuth_deg);
  p[kTiltOffset] = DegToRad(options.initial_mount.tilt_offset_deg);
  p[kRoll] = DegToRad(options.initial_mount.roll_deg);
  for (int g = 0; g < n_groups; ++g) p[kFocal0 + g] = 1.0;

  if (options.initial_from_data) {
    // Each observation alone fixes the axis offsets to first order: median over observations.
    std::vector<double> pan0, tilt0;
    for (const auto& o : obs) {
      const Intrinsics k = IntrinsicsAtZoom(lens, LensCalibration{}, o.zoom);
      const Eigen::Vector3d d = o.gcp_in_enu - center_in_enu;
      const double az = std::atan2(d.x(), d.y());
      const double dep = std::atan2(-d.z(), d.head<2>().norm());
      const Eigen::Vector2d x = Undistort(k, Eigen::Vector2d((o.pixel.x() - k.cx) / k.fx,
                                                             (o.pixel.y() - k.cy) / k.fy));
      pan0.push_back(std::remainder(az - std::atan(x.x()) - DegToRad(o.pan_deg), 2.0 * M_PI));
      tilt0.push_back(dep - std::atan(x.y()) - DegToRad(o.tilt_deg));
    }
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    p[kPanZero] = median(pan0);
    p[kTiltOffset] = median(tilt0);
  }

  std::vector<int> free;
  free.push_back(kPanZero);
  free.push_back(kTiltOffset);
  if (options.solve_roll) free.push_back(kRoll);
  if (options.solve_principal) {
    free.push_back(kCx);
    free.push_back(kCy);
  }
  if (options.solve_focal) {
    for (int g = 0; g < n_groups; ++g) free.push_back(kFocal0 + g);
  }
  // Determined by the data alone (k1 and the GCP positions have informative priors).
  const int n_free_core = static_cast<int>(free.size());
  const bool solve_k1 = options.k1_prior_sigma > 0.0;
  if (solve_k1) free.push_back(kK1);
  const int n_free_reported = static_cast<int>(free.size());
  // GCP axes: east, north (horizontal sigma), up (vertical sigma).
  const double gcp_sigma[3] = {options.gcp_horizontal_sigma_m, options.gcp_horizontal_sigma_m,
                               options.gcp_vertical_sigma_m};
  std::vector<int> gcp_free;  // parameter indices of the solved GCP axes
  for (int g = 0; g < n_gcps; ++g) {
    for (int a = 0; a < 3; ++a) {
      if (gcp_sigma[a] > 0.0) gcp_free.push_back(model.gcp0 + 3 * g + a);
    }
  }
  const int gcp_free0 = static_cast<int>(free.size());
  free.insert(free.end(), gcp_free.begin(), gcp_free.end());
  for (int z = 0; z < n_zooms; ++z) free.push_back(model.zoom0 + z);
  for (int f = 0; f < 2 * n_frames; ++f) free.push_back(model.frame0 + f);
  const int n_free = static_cast<int>(free.size());
  const int n_obs_res = 2 * static_cast<int>(obs.size());
  const int n_prior = (options.solve_principal ? 2 : 0) + (options.solve_focal ? n_groups : 0) +
                      (solve_k1 ? 1 : 0) + static_cast<int>(gcp_free.size()) + n_zooms +
                      2 * n_frames;
  const int n_res = n_obs_res + n_prior;
  if (n_obs_res < n_free_core) {
    throw std::invalid_argument("CalibrateCamera: " + std::to_string(obs.size()) +
                                " observations cannot determine " + std::to_string(n_free_core) +
                                " parameters");
  }

  const double behind_penalty = 1e4;
  auto residuals = [&](const Eigen::VectorXd& q) {
    Eigen::VectorXd r(n_res);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const auto px = model.Predict(q, obs[i], slot[i], gcp_slot[i], zoom_slot[i]);
      if (px) {
        r.segment<2>(2 * i) = (obs[i].pixel - *px) / options.pixel_sigma_px;
      } else {
        r.segment<2>(2 * i).setConstant(behind_penalty);
      }
    }
    int k = n_obs_res;
    if (options.solve_principal) {
      r[k++] = q[kCx] / options.principal_prior_sigma_px;
      r[k++] = q[kCy] / options.principal_prior_sigma_px;
    }
    if (options.solve_focal) {
      for (int g = 0; g < n_groups; ++g) r[k++] = (q[kFocal0 + g] - 1.0) / options.focal_prior_sigma;
    }
    if (solve_k1) r[k++] = q[kK1] / options.k1_prior_sigma;
    for (const int idx : gcp_free) r[k++] = q[idx] / gcp_sigma[(idx - model.gcp0) % 3];
    for (int z = 0; z < n_zooms; ++z) r[k++] = q[model.zoom0 + z] / options.zoom_report_sigma;
    const double pointing_sigma_rad = DegToRad(options.frame_pointing_sigma_deg);
    for (int f = 0; f < 2 * n_frames; ++f) r[k++] = q[model.frame0 + f] / pointing_sigma_rad;
    return r;
  };
  auto jacobian = [&](const Eigen::VectorXd& q) {
    Eigen::MatrixXd jac(n_res, n_free);
    for (int c = 0; c < n_free; ++c) {
      const int idx = free[c];
      const bool is_gcp = model.gcp0 >= 0 && idx >= model.gcp0 && idx < model.gcp0 + 3 * n_gcps;
      const bool is_zoom = model.zoom0 >= 0 && idx >= model.zoom0 && idx < model.zoom0 + n_zooms;
      const double h =
          idx <= kRoll ? 1e-7 : (idx <= kCy ? 1e-4 : (is_gcp ? 1e-4 : (is_zoom ? 1e-6 : 1e-7)));
      Eigen::VectorXd qp = q, qm = q;
      qp[idx] += h;
      qm[idx] -= h;
      jac.col(c) = (residuals(qp) - residuals(qm)) / (2.0 * h);
    }
    return jac;
  };

  CameraCalibration out;
  Eigen::VectorXd r = residuals(p);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  Eigen::MatrixXd jtj;
  for (out.iterations = 0; out.iterations < options.max_iterations; ++out.iterations) {
    const Eigen::MatrixXd jac = jacobian(p);
    jtj = jac.transpose() * jac;
    const Eigen::VectorXd g = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd delta = a.ldlt().solve(-g);
      Eigen::VectorXd q = p;
      for (int c = 0; c < n_free; ++c) q[free[c]] += delta[c];
      const Eigen::VectorXd rq = residuals(q);
      const double cq = rq.squaredNorm();
      if (cq < cost) {
        const double rel = (cost - cq) / std::max(cost, 1e-300);
        p = q;
        r = rq;
        cost = cq;
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
        if (rel < 1e-12 || delta.norm() < 1e-12) out.converged = true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) {
      out.converged = true;  // no step lowers the cost: at the minimum to numerical precision
      break;
    }
    if (out.converged) break;
  }
  {
    const Eigen::MatrixXd jac = jacobian(p);
    jtj = jac.transpose() * jac;
  }

  // Outputs.
  out.mount.pan_zero_azimuth_deg = RadToDeg(p[kPanZero]);
  out.mount.pan_zero_azimuth_deg = std::fmod(out.mount.pan_zero_azimuth_deg + 360.0, 360.0);
  out.mount.tilt_offset_deg = RadToDeg(p[kTiltOffset]);
  out.mount.roll_deg = RadToDeg(p[kRoll]);
  out.principal_offset_px = Eigen::Vector2d(p[kCx], p[kCy]);
  for (int g = 0; g < n_groups; ++g) {
    out.focal_scale_by_zoom.emplace_back(model.group_zoom[g], p[kFocal0 + g]);
  }
  const int dof = n_res - n_free;
  const double chi2 = r.squaredNorm();
  out.sigma0 = dof > 0 ? std::sqrt(chi2 / dof) : 1.0;
  const Eigen::MatrixXd cov =
      jtj.ldlt().solve(Eigen::MatrixXd::Identity(n_free, n_free)) * out.sigma0 * out.sigma0;
  out.k1_offset = p[kK1];
  for (int c = 0; c < n_free_reported; ++c) {  // the per-frame pointing is not reported
    const int idx = free[c];
    std::string name;
    double value = p[idx], se = std::sqrt(std::max(0.0, cov(c, c)));
    switch (idx) {
      case kPanZero: name = "pan_zero_azimuth_deg"; value = out.mount.pan_zero_azimuth_deg;
        se = RadToDeg(se); break;
      case kTiltOffset: name = "tilt_offset_deg"; value = RadToDeg(value); se = RadToDeg(se); break;
      case kRoll: name = "roll_deg"; value = RadToDeg(value); se = RadToDeg(se); break;
      case kCx: name = "principal_offset_x_px"; break;
      case kCy: name = "principal_offset_y_px"; break;
      case kK1: name = "k1_offset"; break;
      default: {
        char buf[64];
        std::snprintf(buf, sizeof(buf), "focal_scale@zoom=%.3f", model.group_zoom[idx - kFocal0]);
        name = buf;
      }
    }
    out.parameter_names.push_back(name);
    out.values.push_back(value);
    out.std_errors.push_back(se);
  }
  for (int g = 0; g < n_gcps; ++g) {
    GcpCorrection gc;
    gc.gcp_id = gcp_ids[g];
    gc.correction_enu_m = p.segment<3>(model.gcp0 + 3 * g);
    out.gcp_corrections.push_back(gc);
  }
  for (std::size_t c = 0; c < gcp_free.size(); ++c) {
    const int rel = gcp_free[c] - model.gcp0;
    out.gcp_corrections[rel / 3].std_error_m[rel % 3] =
        std::sqrt(std::max(0.0, cov(gcp_free0 + c, gcp_free0 + c)));
  }
  double sum_px2 = 0.0, sum_m2 = 0.0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    CalibrationResidual res;
    res.gcp_id = obs[i].gcp_id;
    res.zoom = obs[i].zoom;
    // Against the calibrated model alone (no per-frame pointing or zoom correction) and the
    // solved GCP position: the head's pointing and zoom errors stay in the residual, as in the
    // frames the calibration will be used for.
    const auto px = model.Predict(p, obs[i], -1, gcp_slot[i]);
    res.residual_px = px ? Eigen::Vector2d(obs[i].pixel - *px)
                         : Eigen::Vector2d(r.segment<2>(2 * i) * options.pixel_sigma_px);
    res.residual_px_norm = res.residual_px.norm();
    res.range_m = (obs[i].gcp_in_enu - center_in_enu).norm();
    const double fx = IntrinsicsAtZoom(lens, out.LensAt(obs[i].zoom), obs[i].zoom).fx;
    res.residual_m = res.residual_px_norm / fx * res.range_m;
    sum_px2 += res.residual_px_norm * res.residual_px_norm;
    sum_m2 += res.residual_m * res.residual_m;
    out.residuals.push_back(res);
  }
  out.rms_px = std::sqrt(sum_px2 / obs.size());
  out.rms_m = std::sqrt(sum_m2 / obs.size());
  if (options.k1_prior_sigma > 0.0) out.k1_status = "solved";
  return out;
}

}  // namespace

CameraCalibration CalibrateCamera(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                                  const std::vector<GcpObservation>& obs,
                                  const CalibrationOptions& options) {
  options.Check();
  lens.Check();
  CameraCalibration out = SolveCalibration(center_in_enu, lens, obs, options);
  // The data's share of k1's information: the standard error before the a-posteriori scaling
  // (sigma0 scales the data and the prior alike), against the prior alone.
  const double se = out.sigma0 > 0.0 ? out.StdError("k1_offset") / out.sigma0 : 0.0;
  if (options.k1_prior_sigma <= 0.0 || !(se > options.k1_max_se_share * options.k1_prior_sigma)) {
    return out;
  }
  CalibrationOptions datasheet = options;
  datasheet.k1_prior_sigma = 0.0;
  out = SolveCalibration(center_in_enu, lens, obs, datasheet);
  char why[128];
  std::snprintf(why, sizeof(why),
                "datasheet: not determined by the frames (standard error %.4f of prior %.4f, "
                "before the a-posteriori scaling)", se,
                options.k1_prior_sigma);
  out.k1_status = why;
  return out;
}

nlohmann::json CalibrationToJson(const CameraCalibration& c) {
  nlohmann::json j;
  j["pan_zero_azimuth_deg"] = c.mount.pan_zero_azimuth_deg;
  j["tilt_offset_deg"] = c.mount.tilt_offset_deg;
  j["roll_deg"] = c.mount.roll_deg;
  j["principal_offset_px"] = {c.principal_offset_px.x(), c.principal_offset_px.y()};
  nlohmann::json fs = nlohmann::json::array();
  for (const auto& [z, s] : c.focal_scale_by_zoom) fs.push_back({z, s});
  j["focal_scale_by_zoom"] = fs;
  j["k1_offset"] = c.k1_offset;
  j["k1_status"] = c.k1_status;
  if (!c.gcp_corrections.empty()) {
    nlohmann::json gcs = nlohmann::json::array();
    for (const auto& g : c.gcp_corrections) {
      gcs.push_back({{"gcp", g.gcp_id},
                     {"correction_enu_m",
                      {g.correction_enu_m.x(), g.correction_enu_m.y(), g.correction_enu_m.z()}},
                     {"std_error_m", {g.std_error_m.x(), g.std_error_m.y(), g.std_error_m.z()}}});
    }
    j["gcp_corrections"] = gcs;
  }
  nlohmann::json params = nlohmann::json::array();
  for (std::size_t i = 0; i < c.parameter_names.size(); ++i) {
    params.push_back({{"name", c.parameter_names[i]},
                      {"value", c.values[i]},
                      {"std_error", c.std_errors[i]}});
  }
  j["parameters"] = params;
  j["rms_px"] = c.rms_px;
  j["rms_m"] = c.rms_m;
  j["sigma0"] = c.sigma0;
  j["iterations"] = c.iterations;
  j["converged"] = c.converged;
  nlohmann::json res = nlohmann::json::array();
  for (const auto& r : c.residuals) {
    res.push_back({{"gcp", r.gcp_id},
                   {"zoom", r.zoom},
                   {"residual_px", {r.residual_px.x(), r.residual_px.y()}},
                   {"residual_px_norm", r.residual_px_norm},
                   {"residual_m", r.residual_m},
                   {"range_m", r.range_m}});
  }
  j["residuals"] = res;
  return j;
}

CameraCalibration CalibrationFromJson(const nlohmann::json& j, const std::string& where) {
  auto num = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number()) {
      throw std::invalid_argument(where + "." + key + ": missing or not a number");
    }
    return j[key].get<double>();
  };
  if (!j.is_object()) throw std::invalid_argument(where + ": must be an object");
  CameraCalibration c;
  c.mount.pan_zero_azimuth_deg = num("pan_zero_azimuth_deg");
  c.mount.tilt_offset_deg = num("tilt_offset_deg");
  c.mount.roll_deg = num("roll_deg");
  const auto& po = j.value("principal_offset_px", nlohmann::json());
  if (!po.is_array() || po.size() != 2 || !po[0].is_number() || !po[1].is_number()) {
    throw std::invalid_argument(where + ".principal_offset_px: must be [x, y] numbers");
  }
  c.principal_offset_px = Eigen::Vector2d(po[0].get<double>(), po[1].get<double>());
  const auto& fs = j.value("focal_scale_by_zoom", nlohmann::json());
  if (!fs.is_array() || fs.empty()) {
    throw std::invalid_argument(where + ".focal_scale_by_zoom: must be a non-empty [[zoom, s]...]");
  }
  for (std::size_t i = 0; i < fs.size(); ++i) {
    const auto& e = fs[i];
    if (!e.is_array() || e.size() != 2 || !e[0].is_number() || !e[1].is_number() ||
        !(e[1].get<double>() > 0.0) || (i > 0 && e[0].get<double>() <= fs[i - 1][0].get<double>())) {
      throw std::invalid_argument(where + ".focal_scale_by_zoom[" + std::to_string(i) +
                                  "]: must be [zoom, scale > 0] with zoom increasing");
    }
    c.focal_scale_by_zoom.emplace_back(e[0].get<double>(), e[1].get<double>());
  }
  if (j.contains("k1_offset")) {
    const auto& k = j["k1_offset"];
    if (!k.is_number() || !(std::abs(k.get<double>()) <= 1.0)) {
      throw std::invalid_argument(where + ".k1_offset: must be a number in [-1, 1]");
    }
    c.k1_offset = k.get<double>();
    c.k1_status = "solved";
  }
  if (j.contains("k1_status")) {
    if (!j["k1_status"].is_string()) {
      throw std::invalid_argument(where + ".k1_status: must be a string");
    }
    c.k1_status = j["k1_status"].get<std::string>();
  }
  c.rms_px = j.value("rms_px", 0.0);
  c.rms_m = j.value("rms_m", 0.0);
  c.sigma0 = j.value("sigma0", 0.0);
  c.converged = j.value("converged", true);
  return c;
}

}  // namespace icewatch::measure
