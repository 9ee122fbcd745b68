#include "measure/coarse_mount.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace icewatch::measure {

namespace {

std::string Num(double v) { return std::to_string(v); }

// Nominal field of view (deg) at a zoom.
Eigen::Vector2d FieldOfViewDeg(const LensDatasheet& lens, double zoom) {
  const Intrinsics k = IntrinsicsAtZoom(lens, LensCalibration{}, zoom);
  return {2.0 * RadToDeg(std::atan(0.5 * k.width / k.fx)),
          2.0 * RadToDeg(std::atan(0.5 * k.height / k.fy))};
}

double DepressionDeg(const Eigen::Vector3d& center, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - center;
  return RadToDeg(std::atan2(-d.z(), d.head<2>().norm()));
}

}  // namespace

void MountSweepOptions::Check() const {
  if (!(marker_side_m > 0.0)) {
    throw std::invalid_argument("MountSweepOptions.marker_side_m: must be > 0, got " +
                                Num(marker_side_m));
  }
  if (!(marker_px >= 4.0 && marker_px <= 500.0)) {
    throw std::invalid_argument("MountSweepOptions.marker_px: must be in [4, 500], got " +
                                Num(marker_px));
  }
  if (!(overlap >= 0.0 && overlap <= 0.9)) {
    throw std::invalid_argument("MountSweepOptions.overlap: must be in [0, 0.9], got " +
                                Num(overlap));
  }
  if (!(tilt_prior_deg >= 0.0 && tilt_prior_deg <= 30.0)) {
    throw std::invalid_argument("MountSweepOptions.tilt_prior_deg: must be in [0, 30], got " +
                                Num(tilt_prior_deg));
  }
  if (sweep_gcps < 1) {
    throw std::invalid_argument("MountSweepOptions.sweep_gcps: must be >= 1, got " +
                                std::to_string(sweep_gcps));
  }
}

void CoarseMountOptions::Check() const {
  if (!(agree_deg > 0.0 && agree_deg <= 20.0)) {
    throw std::invalid_argument("CoarseMountOptions.agree_deg: must be in (0, 20], got " +
                                Num(agree_deg));
  }
  if (!(tilt_prior_deg >= 0.0 && tilt_prior_deg <= 30.0)) {
    throw std::invalid_argument("CoarseMountOptions.tilt_prior_deg: must be in [0, 30], got " +
                                Num(tilt_prior_deg));
  }
  if (min_gcps < 1) {
    throw std::invalid_argument("CoarseMountOptions.min_gcps: must be >= 1, got " +
                                std::to_string(min_gcps));
  }
}

MountSweepPlan PlanMountSweep(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                              const std::vector<Eigen::Vector3d>& gcps_in_enu, double tilt_min_deg,
                              double tilt_max_deg, const MountSweepOptions& options) {
  options.Check();
  lens.Check();
  if (gcps_in_enu.empty()) throw std::invalid_argument("PlanMountSweep: no GCPs");
  if (!(tilt_max_deg > tilt_min_deg)) {
    throw std::invalid_argument("PlanMountSweep: tilt range [" + Num(tilt_min_deg) + ", " +
                                Num(tilt_max_deg) + "] is empty");
  }
  // The nearest sweep_gcps GCPs.
  std::vector<int> order(gcps_in_enu.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    order[i] = static_cast<int>(i);
    if (!((gcps_in_enu[i] - center_in_enu).head<2>().norm() > 0.5)) {
      throw std::invalid_argument("PlanMountSweep: GCP " + std::to_string(i) +
                                  " is within 0.5 m of the camera");
    }
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return (gcps_in_enu[a] - center_in_enu).norm() < (gcps_in_enu[b] - center_in_enu).norm();
  });
  order.resize(std::min<std::size_t>(order.size(), options.sweep_gcps));
  MountSweepPlan plan;
  plan.gcps_resolved = order;
  const double far_m = (gcps_in_enu[order.back()] - center_in_enu).norm();
  // Focal length (px) putting marker_px across the marker at the farthest of them.
  const double f_px = options.marker_px * far_m / options.marker_side_m;
  const double f_mm = f_px * lens.pixel_um * 1e-3;
  const std::optional<double> zoom = InvertCurve(lens.zoom_curve_mm, f_mm);
  plan.zoom = zoom ? *zoom : (f_mm < lens.zoom_curve_mm.front().second ? 0.0 : 1.0);
  plan.zoom = std::clamp(plan.zoom, 0.0, 1.0);
  const Eigen::Vector2d fov = FieldOfViewDeg(lens, plan.zoom);
  plan.hfov_deg = fov.x();
  plan.vfov_deg = fov.y();

  // Tilt readings that can show each of the GCPs: its depression -+ the tilt prior.
  double lo = 1e9, hi = -1e9;
  for (int i : order) {
    const double dep = DepressionDeg(center_in_enu, gcps_in_enu[i]);
    lo = std::min(lo, dep - options.tilt_prior_deg);
    hi = std::max(hi, dep + options.tilt_prior_deg);
  }
  const double step_v = plan.vfov_deg * (1.0 - options.overlap);
  plan.rows = std::max(1, static_cast<int>(std::ceil((hi - lo) / step_v - 1e-9)));
  const double step_h = plan.hfov_deg * (1.0 - options.overlap);
  plan.frames_per_row = std::max(1, static_cast<int>(std::ceil(360.0 / step_h - 1e-9)));
  const double pan_step = 360.0 / plan.frames_per_row;
  for (int r = 0; r < plan.rows; ++r) {
    const double tilt =
        std::clamp(lo + (r + 0.5) * (hi - lo) / plan.rows, tilt_min_deg, tilt_max_deg);
    for (int k = 0; k < plan.frames_per_row; ++k) {
      const int kk = r % 2 == 0 ? k : plan.frames_per_row - 1 - k;
      plan.poses.push_back({WrapDeg180(-180.0 + (kk + 0.5) * pan_step), tilt, plan.zoom});
    }
  }
  return plan;
}

bool MountFromSighting(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                       const MountSighting& s, MountOffsets* mount) {
  const Intrinsics k = IntrinsicsAtZoom(lens, LensCalibration{}, s.zoom);
  const Eigen::Vector3d r = CamRayFromPixel(k, s.pixel);  // (x, y, 1), undistorted
  const double x = r.x(), y = r.y();
  const Eigen::Vector3d d = s.gcp_in_enu - center_in_enu;
  if (!(d.norm() > 0.0)) return false;
  const double azimuth = std::atan2(d.x(), d.y());
  const double sin_dep = -d.z() / d.norm();
  // With depression a of the optical axis (roll 0) the ray's downward component, over its
  // length, is (y cos a + sin a) / |r| = sqrt(1 + y^2) sin(a + atan y) / |r|.
  const double arg = sin_dep * r.norm() / std::sqrt(1.0 + y * y);
  if (!(std::abs(arg) <= 1.0)) return false;
  const double depression = std::asin(arg) - std::atan(y);
  // Its horizontal part: x to the right, cos a - y sin a forward.
  const double axis_azimuth =
      azimuth - std::atan2(x, std::cos(depression) - y * std::sin(depression));
  mount->pan_zero_azimuth_deg = std::fmod(RadToDeg(axis_azimuth) - s.pan_deg + 720.0, 360.0);
  mount->tilt_offset_deg = RadToDeg(depression) - s.tilt_deg;
  mount->roll_deg = 0.0;
  return true;
}

CoarseMount SolveCoarseMount(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                             const std::vector<MountSighting>& sightings,
                             const CoarseMountOptions& options) {
  options.Check();
  CoarseMount out;
  std::vector<MountOffsets> single(sightings.size());
  std::vector<bool> usable(sightings.size(), false);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < sightings.size(); ++i) {
    seen.insert(sightings[i].gcp_id);
    usable[i] = MountFromSighting(center_in_enu, lens, sightings[i], &single[i]) &&
                std::abs(single[i].tilt_offset_deg) <= options.tilt_prior_deg + options.agree_deg;
  }
  if (static_cast<int>(seen.size()) < options.min_gcps) {
    out.problem = "markers of " + std::to_string(seen.size()) + " GCP(s) found, " +
                  std::to_string(options.min_gcps) + " needed";
    return out;
  }
  // Consensus: the single-sighting mount with the most distinct GCPs (then sightings) within
  // agree_deg of it.
  int best = -1, best_gcps = 0, best_n = 0;
  std::vector<int> best_inliers;
  for (std::size_t i = 0; i < sightings.size(); ++i) {
    if (!usable[i]) continue;
    std::vector<int> in;
    std::set<std::string> ids;
    for (std::size_t j = 0; j < sightings.size(); ++j) {
      if (!usable[j]) continue;
      const double dp =
          WrapDeg180(single[j].pan_zero_azimuth_deg - single[i].pan_zero_azimuth_deg);
      const double dt = single[j].tilt_offset_deg - single[i].tilt_offset_deg;
      if (std::abs(dp) <= options.agree_deg && std::abs(dt) <= options.agree_deg) {
        in.push_back(static_cast<int>(j));
        ids.insert(sightings[j].gcp_id);
      }
    }
    const int g = static_cast<int>(ids.size()), n = static_cast<int>(in.size());
    if (g > best_gcps || (g == best_gcps && n > best_n)) {
      best = static_cast<int>(i);
      best_gcps = g;
      best_n = n;
      best_inliers = in;
    }
  }
  if (best < 0 || best_gcps < options.min_gcps) {
    out.problem = "markers of " + std::to_string(seen.size()) +
                  " GCP(s) found, but no mount (tilt offset within " +
                  Num(options.tilt_prior_deg) + " deg) fits " + std::to_string(options.min_gcps) +
                  " of them within " + Num(options.agree_deg) +
                  " deg: check the GCP coordinates, the marker ids and the camera position";
    return out;
  }
  // Mean of the inliers' mounts (pan zero as offsets from the consensus seed: no wrap at 0/360).
  const double seed = single[best].pan_zero_azimuth_deg;
  double sum_p = 0.0, sum_t = 0.0;
  for (int j : best_inliers) {
    sum_p += WrapDeg180(single[j].pan_zero_azimuth_deg - seed);
    sum_t += single[j].tilt_offset_deg;
  }
  const double n = static_cast<double>(best_inliers.size());
  out.mount.pan_zero_azimuth_deg = std::fmod(seed + sum_p / n + 720.0, 360.0);
  out.mount.tilt_offset_deg = sum_t / n;
  out.mount.roll_deg = 0.0;
  out.inliers = best_inliers;
  out.gcps = best_gcps;
  std::set<std::string> ids;
  double sum_a2 = 0.0, sum_px2 = 0.0;
  for (int j : best_inliers) {
    ids.insert(sightings[j].gcp_id);
    const double dp = WrapDeg180(single[j].pan_zero_azimuth_deg - out.mount.pan_zero_azimuth_deg);
    const double dt = single[j].tilt_offset_deg - out.mount.tilt_offset_deg;
    sum_a2 += dp * dp + dt * dt;
    CameraView view;
    view.center_in_enu = center_in_enu;
    view.angles = ViewAnglesFromPtz(out.mount, sightings[j].pan_deg, sightings[j].tilt_deg);
    view.intrinsics = IntrinsicsAtZoom(lens, LensCalibration{}, sightings[j].zoom);
    const Projection p = PixelFromEnuPoint(view, sightings[j].gcp_in_enu);
    sum_px2 += p.status == ProjectStatus::kBehindCamera
                   ? 1e8
                   : (p.pixel - sightings[j].pixel).squaredNorm();
  }
  out.gcp_ids.assign(ids.begin(), ids.end());
  out.rms_deg = std::sqrt(sum_a2 / n);
  out.rms_px = std::sqrt(sum_px2 / n);
  out.ok = true;
  return out;
}

}  // namespace icewatch::measure
