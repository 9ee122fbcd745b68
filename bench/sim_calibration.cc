#include "bench/sim_calibration.h"

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>

namespace icewatch::bench {

void SimCalibrationOptions::Check() const {
  if (!(coarse_gsd_m > 0.0) || !(fine_gsd_m > 0.0)) {
    throw std::invalid_argument("SimCalibrationOptions: coarse_gsd_m and fine_gsd_m must be > 0");
  }
  if (!(approach_deg >= 0.0 && approach_deg <= 10.0)) {
    throw std::invalid_argument("SimCalibrationOptions.approach_deg: must be in [0, 10], got " +
                                std::to_string(approach_deg));
  }
  if (!(wide_gsd_m >= 0.0)) {
    throw std::invalid_argument("SimCalibrationOptions.wide_gsd_m: must be >= 0 (0: no wide "
                                "pass), got " + std::to_string(wide_gsd_m));
  }
  if (pair_frames < 0) {
    throw std::invalid_argument("SimCalibrationOptions.pair_frames: must be >= 0, got " +
                                std::to_string(pair_frames));
  }
  if (!(pair_fill > 0.0 && pair_fill < 1.0)) {
    throw std::invalid_argument("SimCalibrationOptions.pair_fill: must be in (0, 1), got " +
                                std::to_string(pair_fill));
  }
  if (frame_offsets.empty()) {
    throw std::invalid_argument("SimCalibrationOptions.frame_offsets: must not be empty");
  }
  for (const auto& o : frame_offsets) {
    if (std::abs(o.x()) >= 0.95 || std::abs(o.y()) >= 0.95) {
      throw std::invalid_argument("SimCalibrationOptions.frame_offsets: fractions must be in "
                                  "(-0.95, 0.95)");
    }
  }
  solver.Check();
  detection.Check();
}

namespace {

// Shoots one frame at (pan, tilt, zoom), approached from below-left (approach < 0) or
// above-right (> 0), and records the marker of `gcp` if found. A head's backlash depends on the
// direction of approach: had each place in the frame its own direction (as it does when the
// camera just steps through them), the backlash would read as a focal scale.
// Every other site marker the frame shows is recorded too, under the same frame index: markers
// seen together measure the intrinsics free of the head's pointing error.
bool Observe(SimCamera& cam, const SiteGcp& gcp, const std::vector<SiteGcp>& all_gcps, double pan,
             double tilt, double zoom, double approach,
             const measure::GcpDetectionOptions& detection, int frame,
             std::vector<measure::GcpObservation>* out) {
  sim::RenderOptions render;
  render.truth_mask = false;
  if (approach != 0.0) cam.MoveTo({pan + approach, tilt + approach, zoom});
  const Capture cap = cam.MoveAndCapture({pan, tilt, zoom}, render);
  bool found = false;
  for (const auto& det : measure::DetectGcpMarkers(cap.frame.image, detection)) {
    for (const SiteGcp& g : all_gcps) {
      if (det.marker_id != g.marker_id) continue;
      measure::GcpObservation o;
      o.gcp_id = g.id;
      o.gcp_in_enu = g.enu;
      o.pixel = det.center_px;
      o.pan_deg = cap.reported.pan_deg;
      o.tilt_deg = cap.reported.tilt_deg;
      o.zoom = cap.reported.zoom;
      o.frame = frame;
      out->push_back(o);
      found = found || g.marker_id == gcp.marker_id;
    }
  }
  return found;
}

struct PairAim {
  double pan_deg = 0.0, tilt_deg = 0.0, zoom = 0.0;
};

// Where to point, and how far to zoom, to hold two GCPs in one frame (within pair_fill of the half
// field of view each way); nullopt if then the farther marker is coarser than wide_gsd_m.
std::optional<PairAim> AimAtPair(const SiteCamera& sc, const measure::CameraCalibration& first,
                                 const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                 const SimCalibrationOptions& options) {
  auto direction = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - sc.center_in_enu;
    return Eigen::Vector2d(std::atan2(d.x(), d.y()), std::atan2(d.z(), d.head<2>().norm()));
  };
  const Eigen::Vector2d da = direction(a), db = direction(b);
  const double half_az = 0.5 * std::abs(std::remainder(da.x() - db.x(), 2.0 * M_PI));
  const double half_el = 0.5 * std::abs(da.y() - db.y());
  const double w = sc.lens.width, h = sc.lens.height;
  // Focal length (pixels) that puts both at pair_fill of the half width / height.
  double f = std::numeric_limits<double>::infinity();
  if (half_az > 1e-6) f = std::min(f, options.pair_fill * 0.5 * w / std::tan(half_az));
  if (half_el > 1e-6) f = std::min(f, options.pair_fill * 0.5 * h / std::tan(half_el));
  const double range = std::max((a - sc.center_in_enu).norm(), (b - sc.center_in_enu).norm());
  const double scale = first.LensAt(0.0).focal_scale;
  const double f_max = sc.lens.zoom_curve_mm.back().second * 1e3 / sc.lens.pixel_um * scale;
  f = std::min(f, f_max);
  if (!std::isfinite(f) || range / f > options.wide_gsd_m) return std::nullopt;
  const std::optional<double> zoom =
      measure::InvertCurve(sc.lens.zoom_curve_mm, f * sc.lens.pixel_um * 1e-3 / scale);
  if (!zoom) return std::nullopt;
  // The optical axis along the mean of the two directions.
  const double az = da.x() + 0.5 * std::remainder(db.x() - da.x(), 2.0 * M_PI);
  const double el = 0.5 * (da.y() + db.y());
  const Eigen::Vector3d mid =
      sc.center_in_enu + 100.0 * Eigen::Vector3d(std::sin(az) * std::cos(el),
                                                 std::cos(az) * std::cos(el), std::sin(el));
  const measure::AimResult axis = measure::AimAtGroundPoint(
      sc.center_in_enu, first.mount, sc.lens, first.LensAt(*zoom), mid, options.wide_gsd_m);
  return PairAim{axis.pan_deg, axis.tilt_deg, *zoom};
}

}  // namespace

std::vector<SimCameraCalibration> CalibrateSimCameras(const SiteKnowledge& site,
                                                      std::vector<SimCamera>& cameras,
                                                      const SimCalibrationOptions& options) {
  options.Check();
  if (cameras.size() != site.cameras.size()) {
    throw std::invalid_argument("CalibrateSimCameras: one SimCamera per site camera expected");
  }
  std::vector<SimCameraCalibration> results;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const SiteCamera& sc = site.cameras[c];
    SimCameraCalibration res;
    res.camera_id = sc.id;
    // Coarse pass: the nominal mount (pan zero unknown: 0), nominal lens.
    measure::CameraCalibration nominal;
    nominal.focal_scale_by_zoom = {{0.0, 1.0}};
    std::vector<measure::GcpObservation> coarse;
    for (const SiteGcp& g : site.gcps) {
      const measure::AimResult aim = measure::AimAtGroundPoint(
          sc.center_in_enu, nominal.mount, sc.lens, nominal.LensAt(0.0), g.enu,
          options.coarse_gsd_m);
      ++res.frames;
      if (!Observe(cameras[c], g, site.gcps, aim.pan_deg, aim.tilt_deg, aim.zoom, 0.0,
                   options.detection, res.frames, &coarse)) {
        ++res.missed;
      }
    }
    if (coarse.size() < 3) {
      throw std::runtime_error("calibration of camera " + sc.id + ": only " +
                               std::to_string(coarse.size()) + " of " +
                               std::to_string(site.gcps.size()) +
                               " GCP markers found in the first pass (need 3)");
    }
    measure::CalibrationOptions coarse_opts = options.solver;
    coarse_opts.solve_roll = false;
    coarse_opts.solve_principal = false;
    coarse_opts.solve_focal = false;
    const measure::CameraCalibration first =
        measure::CalibrateCamera(sc.center_in_enu, sc.lens, coarse, coarse_opts);

    // Fine passes: each GCP at several places in the frame, zoomed in, then as wide as its
    // marker allows.
    std::vector<measure::GcpObservation> all = coarse;
    int shot = 0;  // alternates the approach, balanced over the places in the frame
    for (const SiteGcp& g : site.gcps) {
      const measure::AimResult fine = measure::AimAtGroundPoint(
          sc.center_in_enu, first.mount, sc.lens, first.LensAt(0.0), g.enu, options.fine_gsd_m);
      std::vector<measure::AimResult> aims = {fine};
      if (options.wide_gsd_m > 0.0) {
        const measure::AimResult wide = measure::AimAtGroundPoint(
            sc.center_in_enu, first.mount, sc.lens, first.LensAt(0.0), g.enu, options.wide_gsd_m);
        if (wide.zoom < fine.zoom - 0.02) aims.push_back(wide);
      }
      for (const measure::AimResult& aim : aims) {
        const measure::Intrinsics k =
            measure::IntrinsicsAtZoom(sc.lens, first.LensAt(aim.zoom), aim.zoom);
        const double half_h = measure::RadToDeg(std::atan(0.5 * k.width / k.fx));
        const double half_v = measure::RadToDeg(std::atan(0.5 * k.height / k.fy));
        for (const auto& off : options.frame_offsets) {
          // Putting the target right of centre means turning the camera left.
          ++res.frames;
          const double approach = (shot++ % 2 == 0 ? -1.0 : 1.0) * options.approach_deg;
          if (!Observe(cameras[c], g, site.gcps, aim.pan_deg - off.x() * half_h,
                       aim.tilt_deg - off.y() * half_v, aim.zoom, approach, options.detection,
                       res.frames, &all)) {
            ++res.missed;
          }
        }
      }
    }
    // Pair pass: the longest focal length that holds both, if both markers are big enough there.
    for (std::size_t i = 0; i < site.gcps.size() && options.pair_frames > 0; ++i) {
      for (std::size_t j = i + 1; j < site.gcps.size(); ++j) {
        const std::optional<PairAim> aim =
            AimAtPair(sc, first, site.gcps[i].enu, site.gcps[j].enu, options);
        if (!aim) continue;
        // A marker board may face away from this camera (reservoir-a: gcp-7 is edge-on to
        // cam-east), and one frame of a pair may miss a marker: all are shot, the solver uses
        // what they show.
        for (int k = 0; k < options.pair_frames; ++k) {
          ++res.frames;
          ++res.pair_frames;
          const double approach = (shot++ % 2 == 0 ? -1.0 : 1.0) * options.approach_deg;
          std::vector<measure::GcpObservation> seen;
          Observe(cameras[c], site.gcps[i], site.gcps, aim->pan_deg, aim->tilt_deg, aim->zoom,
                  approach, options.detection, res.frames, &seen);
          if (seen.size() >= 2) ++res.pair_frames_used;
          all.insert(all.end(), seen.begin(), seen.end());
        }
      }
    }
    measure::CalibrationOptions fine_opts = options.solver;
    fine_opts.initial_mount = first.mount;
    fine_opts.initial_from_data = false;
    res.calibration = measure::CalibrateCamera(sc.center_in_enu, sc.lens, all, fine_opts);
    res.observations = std::move(all);
    results.push_back(std::move(res));
  }
  return results;
}

int FramesWithSeveralMarkers(const std::vector<measure::GcpObservation>& observations) {
  std::map<int, int> per_frame;
  for (const auto& o : observations) {
    if (o.frame >= 0) ++per_frame[o.frame];
  }
  int several = 0;
  for (const auto& [frame, count] : per_frame) several += count >= 2 ? 1 : 0;
  return several;
}

nlohmann::json CalibrationFileJson(const std::vector<SimCameraCalibration>& calibrations) {
  nlohmann::json j;
  j["format"] = "icewatch-calibration/1";
  nlohmann::json cams = nlohmann::json::object();
  for (const auto& c : calibrations) {
    nlohmann::json cj = measure::CalibrationToJson(c.calibration);
    cj["frames"] = c.frames;
    cj["missed"] = c.missed;
    cj["pair_frames"] = c.pair_frames;
    cj["pair_frames_used"] = c.pair_frames_used;
    cams[c.camera_id] = cj;
  }
  j["cameras"] = cams;
  return j;
}

}  // namespace icewatch::bench
