// Calibration of the simulated cameras from the scenario's GCP targets, as an installer would do
// it: aim at each surveyed GCP with the nominal mount, find the marker, solve the axis offsets
// coarsely, then view each GCP at several places in the frame (focal scale, roll, principal
// point need off-centre views) and solve everything by Levenberg-Marquardt.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench/site_knowledge.h"
#include "bench/sim_camera.h"
#include "measure/calibration.h"
#include "measure/gcp_detection.h"

namespace icewatch::bench {

struct SimCalibrationOptions {
  double coarse_gsd_m = 0.03;  // lateral GSD at the GCP for the first look (marker ~25 px)
  double fine_gsd_m = 0.025;
  // A second fine pass as wide as the marker allows (~13 px at 0.05 m): the principal point and
  // the pan zero trade against each other at one focal length (an offset of c px turns every
  // bearing by c / fx), so only views at very different focal lengths separate them; and the
  // patrol's wide near-field views need a focal scale near zoom 0. 0 disables the pass.
  double wide_gsd_m = 0.05;
  // A pair pass: every two GCPs that fit together in one frame (within pair_fill of the half
  // field of view each way) with both markers at most wide_gsd_m per pixel are shot together
  // pair_frames times. Their separation in the frame measures the focal scale free of the
  // head's pointing error, which single markers cannot. 0 disables the pass.
  int pair_frames = 4;
  double pair_fill = 0.7;
  // Fine-pass frames are approached alternately from this far below-left and above-right.
  double approach_deg = 0.5;
  // Where the GCP is put in the frame in the fine pass: fractions of the half field of view
  // (x right, y down); (0, 0) is the centre.
  std::vector<Eigen::Vector2d> frame_offsets = {{0, 0},     {0.65, 0.55}, {-0.65, -0.55},
                                                {0.65, -0.55}, {-0.65, 0.55}};
  // Zooms within 0.1 of each other share a focal scale: with ~0.05 deg pointing noise per frame
  // a scale per exact zoom would rest on a handful of frames.
  // Each frame's pointing is a parameter (the head's ~0.05 deg per move, a datasheet figure), the
  // markers' centres are good to ~0.3 px.
  measure::CalibrationOptions solver = [] {
    measure::CalibrationOptions o;
    o.zoom_group_tolerance = 0.1;
    o.frame_pointing_sigma_deg = 0.05;
    o.pixel_sigma_px = 0.3;
    return o;
  }();
  measure::GcpDetectionOptions detection;
  void Check() const;
};

struct SimCameraCalibration {
  std::string camera_id;
  measure::CameraCalibration calibration;
  std::vector<measure::GcpObservation> observations;
  int frames = 0;
  int missed = 0;       // frames where the aimed-at marker was not found (pair pass not counted)
  int pair_frames = 0;  // shot by the pair pass
  int pair_frames_used = 0;  // of those, showing two or more markers
};

// How many frames of these observations show two or more markers.
int FramesWithSeveralMarkers(const std::vector<measure::GcpObservation>& observations);

// Moves the cameras (their clocks advance) and renders through them; the solver sees only the
// site knowledge, the reported poses and the detected pixels. cameras[i] is site.cameras[i].
std::vector<SimCameraCalibration> CalibrateSimCameras(const SiteKnowledge& site,
                                                      std::vector<SimCamera>& cameras,
                                                      const SimCalibrationOptions& options);

// {"format": "icewatch-calibration/1", "cameras": {id: CalibrationToJson}}
nlohmann::json CalibrationFileJson(const std::vector<SimCameraCalibration>& calibrations);

}  // namespace icewatch::bench
