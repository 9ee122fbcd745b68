#include "measure/gcp_survey.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>

namespace icewatch::measure {

void GcpSurveyOptions::Check() const {
  if (!(coarse_gsd_m > 0.0) || !(fine_gsd_m > 0.0)) {
    throw std::invalid_argument("GcpSurveyOptions: coarse_gsd_m and fine_gsd_m must be > 0");
  }
  if (!(approach_deg >= 0.0 && approach_deg <= 10.0)) {
    throw std::invalid_argument("GcpSurveyOptions.approach_deg: must be in [0, 10], got " +
                                std::to_string(approach_deg));
  }
  if (!(wide_gsd_m >= 0.0)) {
    throw std::invalid_argument("GcpSurveyOptions.wide_gsd_m: must be >= 0 (0: no wide "
                                "pass), got " + std::to_string(wide_gsd_m));
  }
  if (pair_frames < 0) {
    throw std::invalid_argument("GcpSurveyOptions.pair_frames: must be >= 0, got " +
                                std::to_string(pair_frames));
  }
  if (!(pair_fill > 0.0 && pair_fill < 1.0)) {
    throw std::invalid_argument("GcpSurveyOptions.pair_fill: must be in (0, 1), got " +
                                std::to_string(pair_fill));
  }
  if (sweep_stop_gcps != 0 && sweep_stop_gcps < coarse_mount.min_gcps) {
    throw std::invalid_argument(
        "GcpSurveyOptions.sweep_stop_gcps: must be 0 (whole sweep) or >= coarse_mount.min_gcps (" +
        std::to_string(coarse_mount.min_gcps) + "), got " + std::to_string(sweep_stop_gcps));
  }
  if (frame_offsets.empty()) {
    throw std::invalid_argument("GcpSurveyOptions.frame_offsets: must not be empty");
  }
  for (const auto& o : frame_offsets) {
    if (std::abs(o.x()) >= 0.95 || std::abs(o.y()) >= 0.95) {
      throw std::invalid_argument("GcpSurveyOptions.frame_offsets: fractions must be in "
                                  "(-0.95, 0.95)");
    }
  }
  sweep.Check();
  coarse_mount.Check();
  solver.Check();
  detection.Check();
}

namespace {

// Shoots one frame and records every site marker it shows, under one frame index: markers seen
// together measure the intrinsics free of the head's pointing error. True if `wanted` (a marker
// id, -1: none) is among them.
bool Observe(const ShootFunction& shoot, const ShotRequest& request,
             const std::map<int, const SurveyGcp*>& by_marker, int wanted, int frame,
             std::vector<GcpObservation>* out) {
  const ShotResult shot = shoot(request);
  bool found = false;
  for (const GcpDetection& det : shot.markers) {
    const auto it = by_marker.find(det.marker_id);
    if (it == by_marker.end()) continue;
    GcpObservation o;
    o.gcp_id = it->second->id;
    o.gcp_in_enu = it->second->enu;
    o.pixel = det.center_px;
    o.pan_deg = shot.pan_deg;
    o.tilt_deg = shot.tilt_deg;
    o.zoom = shot.zoom;
    o.frame = frame;
    out->push_back(o);
    found = found || det.marker_id == wanted;
  }
  return found;
}

struct PairAim {
  double pan_deg = 0.0, tilt_deg = 0.0, zoom = 0.0;
};

// Where to point, and how far to zoom, to hold two GCPs in one frame (within pair_fill of the half
// field of view each way); nullopt if then the farther marker is coarser than wide_gsd_m.
std::optional<PairAim> AimAtPair(const SurveyCamera& sc, const CameraCalibration& first,
                                 const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                 const GcpSurveyOptions& options) {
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
      InvertCurve(sc.lens.zoom_curve_mm, f * sc.lens.pixel_um * 1e-3 / scale);
  if (!zoom) return std::nullopt;
  // The optical axis along the mean of the two directions.
  const double az = da.x() + 0.5 * std::remainder(db.x() - da.x(), 2.0 * M_PI);
  const double el = 0.5 * (da.y() + db.y());
  const Eigen::Vector3d mid =
      sc.center_in_enu + 100.0 * Eigen::Vector3d(std::sin(az) * std::cos(el),
                                                 std::cos(az) * std::cos(el), std::sin(el));
  const AimResult axis = AimAtGroundPoint(sc.center_in_enu, first.mount, sc.lens,
                                          first.LensAt(*zoom), mid, options.wide_gsd_m);
  return PairAim{axis.pan_deg, axis.tilt_deg, *zoom};
}

// A shot at a pose the head can take: pan wrapped to [-180, 180), tilt inside its range.
ShotRequest Request(const SurveyCamera& sc, std::string key, double pan, double tilt, double zoom,
                    double approach) {
  return ShotRequest{std::move(key), WrapDeg180(pan),
                     std::clamp(tilt, sc.tilt_min_deg, sc.tilt_max_deg), std::clamp(zoom, 0.0, 1.0),
                     approach};
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

// Step 1: the sweep, until enough GCPs agree (or all of it). Fills sweep, sightings, coarse.
void SweepForMount(const SurveyCamera& sc, const std::vector<SurveyGcp>& gcps,
                   const std::map<int, const SurveyGcp*>& by_marker, const ShootFunction& shoot,
                   const GcpSurveyOptions& options, const ProgressFunction& progress,
                   GcpSurveyResult* res) {
  std::vector<Eigen::Vector3d> enu;
  for (const SurveyGcp& g : gcps) enu.push_back(g.enu);
  res->sweep = PlanMountSweep(sc.center_in_enu, sc.lens, enu, sc.tilt_min_deg, sc.tilt_max_deg,
                              options.sweep);
  if (progress) {
    progress("sweep: " + std::to_string(res->sweep.poses.size()) + " frames (" +
             std::to_string(res->sweep.rows) + " rows x " +
             std::to_string(res->sweep.frames_per_row) + ") at zoom " +
             Fixed(res->sweep.zoom, 3) + ", field of view " + Fixed(res->sweep.hfov_deg, 1) +
             " x " + Fixed(res->sweep.vfov_deg, 1) + " deg");
  }
  std::set<std::string> seen;
  for (std::size_t k = 0; k < res->sweep.poses.size(); ++k) {
    const SweepPose& pose = res->sweep.poses[k];
    ShotRequest req;
    req.key = "sweep/" + std::to_string(k);
    req.pan_deg = pose.pan_deg;
    req.tilt_deg = pose.tilt_deg;
    req.zoom = pose.zoom;
    std::vector<GcpObservation> obs;
    ++res->frames;
    ++res->sweep_frames;
    Observe(shoot, req, by_marker, -1, res->frames, &obs);
    for (const GcpObservation& o : obs) {
      res->sightings.push_back(
          {o.gcp_id, o.gcp_in_enu, o.pixel, o.pan_deg, o.tilt_deg, o.zoom, o.frame});
      if (seen.insert(o.gcp_id).second && progress) {
        progress("sweep frame " + std::to_string(k + 1) + "/" +
                 std::to_string(res->sweep.poses.size()) + ": marker of " + o.gcp_id +
                 " at pan " + Fixed(o.pan_deg, 2) + " tilt " + Fixed(o.tilt_deg, 2));
      }
    }
    if (options.sweep_stop_gcps > 0 && !obs.empty() &&
        static_cast<int>(seen.size()) >= options.sweep_stop_gcps) {
      const CoarseMount cm =
          SolveCoarseMount(sc.center_in_enu, sc.lens, res->sightings, options.coarse_mount);
      if (cm.ok && cm.gcps >= options.sweep_stop_gcps) break;
    }
  }
  res->coarse = SolveCoarseMount(sc.center_in_enu, sc.lens, res->sightings, options.coarse_mount);
  if (!res->coarse.ok) {
    std::string ids;
    for (const auto& id : seen) ids += (ids.empty() ? "" : ", ") + id;
    throw GcpSurveyError(
        SurveyProblem::kNoCoarseMount,
        "calibration of camera " + sc.id + ": the sweep of the whole pan circle (" +
            std::to_string(res->sweep_frames) + " frames at zoom " + Fixed(res->sweep.zoom, 3) +
            ") found no coarse mount: " + res->coarse.problem +
            (ids.empty() ? "" : " (seen: " + ids + ")") +
            ". Check that the nearest GCP boards face this camera and are not hidden, that "
            "the marker side is at least " + Fixed(options.sweep.marker_side_m, 2) +
            " m, that the head's tilt offset is within " +
            Fixed(options.sweep.tilt_prior_deg, 1) + " deg, and the frames (overexposed, fog)");
  }
  if (progress) {
    progress("coarse mount: pan zero " + Fixed(res->coarse.mount.pan_zero_azimuth_deg, 2) +
             " deg, tilt offset " + Fixed(res->coarse.mount.tilt_offset_deg, 2) + " deg from " +
             std::to_string(res->coarse.gcps) + " GCPs (scatter " +
             Fixed(res->coarse.rms_deg, 3) + " deg) after " +
             std::to_string(res->sweep_frames) + " sweep frames");
  }
}

}  // namespace

GcpSurveyResult SurveyGcps(const SurveyCamera& sc, const std::vector<SurveyGcp>& gcps,
                           const ShootFunction& shoot, const GcpSurveyOptions& options,
                           const ProgressFunction& progress) {
  options.Check();
  if (gcps.empty()) throw std::invalid_argument("SurveyGcps: camera " + sc.id + ": no GCPs");
  std::map<int, const SurveyGcp*> by_marker;
  for (const SurveyGcp& g : gcps) {
    if (!by_marker.emplace(g.marker_id, &g).second) {
      throw std::invalid_argument("SurveyGcps: GCP " + g.id + ": marker id " +
                                  std::to_string(g.marker_id) + " is used twice");
    }
  }
  GcpSurveyResult res;
  res.camera_id = sc.id;
  SweepForMount(sc, gcps, by_marker, shoot, options, progress, &res);

  // Step 2: each GCP aimed at with the coarse mount, nominal lens.
  CameraCalibration nominal;
  nominal.mount = res.coarse.mount;
  nominal.focal_scale_by_zoom = {{0.0, 1.0}};
  std::vector<GcpObservation> coarse;
  std::set<std::string> coarse_ids;
  for (const SurveyGcp& g : gcps) {
    const AimResult aim = AimAtGroundPoint(sc.center_in_enu, nominal.mount, sc.lens,
                                           nominal.LensAt(0.0), g.enu, options.coarse_gsd_m);
    const ShotRequest req = Request(sc, "aim/" + g.id, aim.pan_deg, aim.tilt_deg, aim.zoom, 0.0);
    ++res.frames;
    if (!Observe(shoot, req, by_marker, g.marker_id, res.frames, &coarse)) ++res.missed;
  }
  for (const auto& o : coarse) coarse_ids.insert(o.gcp_id);
  if (progress) {
    progress("aimed pass: markers of " + std::to_string(coarse_ids.size()) + " of " +
             std::to_string(gcps.size()) + " GCPs");
  }
  if (coarse_ids.size() < 3) {
    std::string missing;
    for (const SurveyGcp& g : gcps) {
      if (!coarse_ids.count(g.id)) missing += (missing.empty() ? "" : ", ") + g.id;
    }
    throw GcpSurveyError(SurveyProblem::kTooFewGcps,
                         "calibration of camera " + sc.id + ": only " +
                             std::to_string(coarse_ids.size()) + " of " +
                             std::to_string(gcps.size()) +
                             " GCP markers found when aimed at with the coarse mount (need 3); "
                             "not found: " + missing +
                             ". Check that those boards face this camera, are not hidden, and "
                             "that their surveyed coordinates are right");
  }
  CalibrationOptions coarse_opts = options.solver;
  coarse_opts.solve_roll = false;
  coarse_opts.solve_principal = false;
  coarse_opts.solve_focal = false;
  coarse_opts.k1_prior_sigma = 0.0;  // a few centred looks: the datasheet lens, surveyed GCPs
  coarse_opts.gcp_horizontal_sigma_m = 0.0;
  coarse_opts.gcp_vertical_sigma_m = 0.0;
  coarse_opts.zoom_report_sigma = 0.0;
  coarse_opts.initial_mount = res.coarse.mount;
  const CameraCalibration first = CalibrateCamera(sc.center_in_enu, sc.lens, coarse, coarse_opts);

  // Step 3: fine passes, each GCP at several places in the frame, zoomed in, then as wide as its
  // marker allows.
  std::vector<GcpObservation> all = coarse;
  int shot = 0;  // alternates the approach, balanced over the places in the frame
  for (const SurveyGcp& g : gcps) {
    const AimResult fine = AimAtGroundPoint(sc.center_in_enu, first.mount, sc.lens,
                                            first.LensAt(0.0), g.enu, options.fine_gsd_m);
    std::vector<std::pair<std::string, AimResult>> aims = {{"fine", fine}};
    if (options.wide_gsd_m > 0.0) {
      const AimResult wide = AimAtGroundPoint(sc.center_in_enu, first.mount, sc.lens,
                                              first.LensAt(0.0), g.enu, options.wide_gsd_m);
      if (wide.zoom < fine.zoom - 0.02) aims.emplace_back("wide", wide);
    }
    int found = 0, tried = 0;
    for (const auto& [pass, aim] : aims) {
      const Intrinsics k = IntrinsicsAtZoom(sc.lens, first.LensAt(aim.zoom), aim.zoom);
      const double half_h = RadToDeg(std::atan(0.5 * k.width / k.fx));
      const double half_v = RadToDeg(std::atan(0.5 * k.height / k.fy));
      for (std::size_t i = 0; i < options.frame_offsets.size(); ++i) {
        const Eigen::Vector2d& off = options.frame_offsets[i];
        // Putting the target right of centre means turning the camera left.
        ++res.frames;
        ++tried;
        const double approach = (shot++ % 2 == 0 ? -1.0 : 1.0) * options.approach_deg;
        const ShotRequest req =
            Request(sc, pass + "/" + g.id + "/" + std::to_string(i), aim.pan_deg - off.x() * half_h,
                    aim.tilt_deg - off.y() * half_v, aim.zoom, approach);
        if (Observe(shoot, req, by_marker, g.marker_id, res.frames, &all)) {
          ++found;
        } else {
          ++res.missed;
        }
      }
    }
    if (progress) {
      progress("fine pass " + g.id + ": marker in " + std::to_string(found) + " of " +
               std::to_string(tried) + " frames");
    }
  }
  // Pair pass: the longest focal length that holds both, if both markers are big enough there.
  for (std::size_t i = 0; i < gcps.size() && options.pair_frames > 0; ++i) {
    for (std::size_t j = i + 1; j < gcps.size(); ++j) {
      const std::optional<PairAim> aim = AimAtPair(sc, first, gcps[i].enu, gcps[j].enu, options);
      if (!aim) continue;
      // A marker board may face away from this camera (reservoir-a: gcp-7 is edge-on to
      // cam-east), and one frame of a pair may miss a marker: all are shot, the solver uses
      // what they show.
      int used = 0;
      for (int k = 0; k < options.pair_frames; ++k) {
        ++res.frames;
        ++res.pair_frames;
        const double approach = (shot++ % 2 == 0 ? -1.0 : 1.0) * options.approach_deg;
        const ShotRequest req =
            Request(sc, "pair/" + gcps[i].id + "+" + gcps[j].id + "/" + std::to_string(k),
                    aim->pan_deg, aim->tilt_deg, aim->zoom, approach);
        std::vector<GcpObservation> seen;
        Observe(shoot, req, by_marker, -1, res.frames, &seen);
        if (seen.size() >= 2) {
          ++res.pair_frames_used;
          ++used;
        }
        all.insert(all.end(), seen.begin(), seen.end());
      }
      if (progress) {
        progress("pair pass " + gcps[i].id + "+" + gcps[j].id + ": both markers in " +
                 std::to_string(used) + " of " + std::to_string(options.pair_frames) + " frames");
      }
    }
  }
  std::set<std::string> seen_ids;
  for (const auto& o : all) seen_ids.insert(o.gcp_id);
  for (const SurveyGcp& g : gcps) {
    if (!seen_ids.count(g.id)) res.gcps_never_seen.push_back(g.id);
  }
  CalibrationOptions fine_opts = options.solver;
  fine_opts.initial_mount = first.mount;
  fine_opts.initial_from_data = false;
  res.calibration = CalibrateCamera(sc.center_in_enu, sc.lens, all, fine_opts);
  res.observations = std::move(all);
  if (progress) {
    progress("solved: pan zero " + Fixed(res.calibration.mount.pan_zero_azimuth_deg, 3) +
             " deg, tilt offset " + Fixed(res.calibration.mount.tilt_offset_deg, 3) +
             " deg, roll " + Fixed(res.calibration.mount.roll_deg, 3) + " deg, k1 offset " +
             Fixed(res.calibration.k1_offset, 4) + " (" + res.calibration.k1_status + "), rms " +
             Fixed(res.calibration.rms_px, 2) + " px / " + Fixed(res.calibration.rms_m, 3) +
             " m over " + std::to_string(res.observations.size()) + " observations");
  }
  return res;
}

int FramesWithSeveralMarkers(const std::vector<GcpObservation>& observations) {
  std::map<int, int> per_frame;
  for (const auto& o : observations) {
    if (o.frame >= 0) ++per_frame[o.frame];
  }
  int several = 0;
  for (const auto& [frame, count] : per_frame) several += count >= 2 ? 1 : 0;
  return several;
}

nlohmann::json SurveyCalibrationJson(const GcpSurveyResult& r) {
  nlohmann::json cj = CalibrationToJson(r.calibration);
  cj["frames"] = r.frames;
  cj["missed"] = r.missed;
  cj["pair_frames"] = r.pair_frames;
  cj["pair_frames_used"] = r.pair_frames_used;
  cj["sweep_frames"] = r.sweep_frames;
  cj["coarse_mount"] = {{"pan_zero_azimuth_deg", r.coarse.mount.pan_zero_azimuth_deg},
                        {"tilt_offset_deg", r.coarse.mount.tilt_offset_deg},
                        {"gcps", r.coarse.gcp_ids},
                        {"rms_deg", r.coarse.rms_deg},
                        {"rms_px", r.coarse.rms_px}};
  cj["gcps_never_seen"] = r.gcps_never_seen;
  return cj;
}

}  // namespace icewatch::measure
