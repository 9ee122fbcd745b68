#include "bench/sim_calibration.h"

#include <cmath>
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
    measure::CalibrationOptions fine_opts = options.solver;
    fine_opts.initial_mount = first.mount;
    fine_opts.initial_from_data = false;
    res.calibration = measure::CalibrateCamera(sc.center_in_enu, sc.lens, all, fine_opts);
    res.observations = std::move(all);
    results.push_back(std::move(res));
  }
  return results;
}

nlohmann::json CalibrationFileJson(const std::vector<SimCameraCalibration>& calibrations) {
  nlohmann::json j;
  j["format"] = "icewatch-calibration/1";
  nlohmann::json cams = nlohmann::json::object();
  for (const auto& c : calibrations) {
    nlohmann::json cj = measure::CalibrationToJson(c.calibration);
    cj["frames"] = c.frames;
    cj["missed"] = c.missed;
    cams[c.camera_id] = cj;
  }
  j["cameras"] = cams;
  return j;
}

}  // namespace icewatch::bench
