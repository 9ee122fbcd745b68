// Calibration of the simulated cameras from the scenario's GCP targets, as an installer would do
// it, by the procedure of measure/gcp_survey.h (the one `icewatch commission` runs over the
// network): sweep the pan circle with no prior on the pan zero, solve a coarse mount from the
// markers found, aim at each GCP, view it at several places in the frame (focal scale, roll,
// principal point need off-centre views) and solve everything by Levenberg-Marquardt.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench/site_knowledge.h"
#include "bench/sim_camera.h"
#include "measure/calibration.h"
#include "measure/gcp_detection.h"
#include "measure/gcp_survey.h"

namespace icewatch::bench {

// The survey's options (measure/gcp_survey.h); the benchmark's defaults are the survey's.
using SimCalibrationOptions = measure::GcpSurveyOptions;
// One camera's survey: calibration, observations, frame counts.
using SimCameraCalibration = measure::GcpSurveyResult;
using measure::FramesWithSeveralMarkers;

// The survey's view of a simulated site: cameras and GCPs as a user knows them.
measure::SurveyCamera SurveyCameraFromSite(const SiteCamera& camera);
std::vector<measure::SurveyGcp> SurveyGcpsFromSite(const SiteKnowledge& site);

// Shoots through a simulated camera (its clock advances): the reported pose and the markers
// detected in the rendered frame, nothing of the truth.
measure::ShotResult ShootSim(SimCamera& camera, const measure::ShotRequest& request,
                             const measure::GcpDetectionOptions& detection);

// Moves the cameras (their clocks advance) and renders through them; the solver sees only the
// site knowledge, the reported poses and the detected pixels. cameras[i] is site.cameras[i].
// progress (may be empty) gets one line per step, prefixed with the camera id.
std::vector<SimCameraCalibration> CalibrateSimCameras(
    const SiteKnowledge& site, std::vector<SimCamera>& cameras,
    const SimCalibrationOptions& options, const measure::ProgressFunction& progress = {});

// {"format": "icewatch-calibration/1", "cameras": {id: SurveyCalibrationJson}}
nlohmann::json CalibrationFileJson(const std::vector<SimCameraCalibration>& calibrations);

}  // namespace icewatch::bench
