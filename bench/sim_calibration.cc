#include "bench/sim_calibration.h"

#include <stdexcept>

namespace icewatch::bench {

measure::SurveyCamera SurveyCameraFromSite(const SiteCamera& camera) {
  measure::SurveyCamera sc;
  sc.id = camera.id;
  sc.center_in_enu = camera.center_in_enu;
  sc.lens = camera.lens;
  sc.tilt_min_deg = camera.tilt_min_deg;
  sc.tilt_max_deg = camera.tilt_max_deg;
  return sc;
}

std::vector<measure::SurveyGcp> SurveyGcpsFromSite(const SiteKnowledge& site) {
  std::vector<measure::SurveyGcp> gcps;
  for (const SiteGcp& g : site.gcps) gcps.push_back({g.id, g.marker_id, g.enu});
  return gcps;
}

measure::ShotResult ShootSim(SimCamera& cam, const measure::ShotRequest& request,
                             const measure::GcpDetectionOptions& detection) {
  sim::RenderOptions render;
  render.truth_mask = false;
  if (request.approach_deg != 0.0) {
    cam.MoveTo({request.pan_deg + request.approach_deg, request.tilt_deg + request.approach_deg,
                request.zoom});
  }
  const Capture cap = cam.MoveAndCapture({request.pan_deg, request.tilt_deg, request.zoom}, render);
  measure::ShotResult shot;
  shot.pan_deg = cap.reported.pan_deg;
  shot.tilt_deg = cap.reported.tilt_deg;
  shot.zoom = cap.reported.zoom;
  shot.markers = measure::DetectGcpMarkers(cap.frame.image, detection);
  return shot;
}

std::vector<SimCameraCalibration> CalibrateSimCameras(const SiteKnowledge& site,
                                                      std::vector<SimCamera>& cameras,
                                                      const SimCalibrationOptions& options,
                                                      const measure::ProgressFunction& progress) {
  options.Check();
  if (cameras.size() != site.cameras.size()) {
    throw std::invalid_argument("CalibrateSimCameras: one SimCamera per site camera expected");
  }
  const std::vector<measure::SurveyGcp> gcps = SurveyGcpsFromSite(site);
  std::vector<SimCameraCalibration> results;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    SimCamera& cam = cameras[c];
    const std::string id = site.cameras[c].id;
    measure::ProgressFunction log;
    if (progress) log = [&](const std::string& line) { progress(id + ": " + line); };
    results.push_back(measure::SurveyGcps(
        SurveyCameraFromSite(site.cameras[c]), gcps,
        [&](const measure::ShotRequest& r) { return ShootSim(cam, r, options.detection); },
        options, log));
  }
  return results;
}

nlohmann::json CalibrationFileJson(const std::vector<SimCameraCalibration>& calibrations) {
  nlohmann::json j;
  j["format"] = "icewatch-calibration/1";
  nlohmann::json cams = nlohmann::json::object();
  for (const auto& c : calibrations) cams[c.camera_id] = measure::SurveyCalibrationJson(c);
  j["cameras"] = cams;
  return j;
}

}  // namespace icewatch::bench
