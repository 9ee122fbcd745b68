// The calibration procedure of one PTZ camera from its site's ground-control markers, as an
// installer runs it, written against a shooting function so that the simulated cameras
// (bench/sim_calibration.h) and the network drivers (icewatch commission) run the same steps:
//   1. sweep the whole pan circle at a wide zoom (no prior on the pan-zero azimuth, the tilt
//      offset within a few degrees: measure/coarse_mount.h) until the markers of enough GCPs
//      agree on a coarse mount;
//   2. aim at every GCP with that mount and solve the axis offsets (measure/calibration.h);
//   3. view each GCP zoomed in at several places in the frame, then as wide as its marker allows,
//      and every pair of GCPs that fits in one frame, and solve everything by
//      Levenberg-Marquardt (pan zero, tilt offset, roll, principal offset, focal scale per zoom).
// The marker id printed on a target says which GCP it is. Only reported head positions and
// detected pixels enter the solution.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "measure/calibration.h"
#include "measure/coarse_mount.h"
#include "measure/gcp_detection.h"

namespace icewatch::measure {

struct SurveyCamera {
  std::string id;
  Eigen::Vector3d center_in_enu = Eigen::Vector3d::Zero();
  LensDatasheet lens;
  double tilt_min_deg = -90.0;  // the head's tilt range (datasheet)
  double tilt_max_deg = 90.0;
};

struct SurveyGcp {
  std::string id;
  int marker_id = 0;  // the ArUco id printed on its target
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();
};

// One frame to shoot: move to (pan, tilt, zoom), wait until still, grab a frame, read the head
// position back, find the markers. The survey asks for pan in [-180, 180) and tilt within the
// camera's range (the approach move may go past them).
struct ShotRequest {
  // Names the shot within one camera's survey; the same on a rerun with the same inputs (a
  // shooting function may answer a rerun's shot from a record of the first run).
  std::string key;
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
  double zoom = 0.0;
  // != 0: first move to (pan + approach, tilt + approach), so that the head arrives from one
  // side (its backlash depends on the direction of approach).
  double approach_deg = 0.0;
};

struct ShotResult {
  double pan_deg = 0.0;  // the head's reported position for the frame
  double tilt_deg = 0.0;
  double zoom = 0.0;
  std::vector<GcpDetection> markers;
};

// Throws on a camera failure (the survey lets it through).
using ShootFunction = std::function<ShotResult(const ShotRequest&)>;
using ProgressFunction = std::function<void(const std::string&)>;

struct GcpSurveyOptions {
  MountSweepOptions sweep;
  CoarseMountOptions coarse_mount;
  // The sweep stops once the markers of this many GCPs agree on a mount (>= coarse_mount.
  // min_gcps); 0: the whole sweep is shot.
  int sweep_stop_gcps = 2;
  double coarse_gsd_m = 0.03;  // lateral GSD at the GCP for the first aimed look (marker ~25 px)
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
  CalibrationOptions solver = [] {
    CalibrationOptions o;
    o.zoom_group_tolerance = 0.1;
    o.frame_pointing_sigma_deg = 0.05;
    o.pixel_sigma_px = 0.3;
    return o;
  }();
  GcpDetectionOptions detection;
  void Check() const;  // throws std::invalid_argument naming the field
};

struct GcpSurveyResult {
  std::string camera_id;
  MountSweepPlan sweep;
  int sweep_frames = 0;  // shot (the sweep stops early once the markers agree)
  std::vector<MountSighting> sightings;
  CoarseMount coarse;
  CameraCalibration calibration;
  std::vector<GcpObservation> observations;  // what the final solve used
  int frames = 0;       // every frame shot, the sweep included
  int missed = 0;       // aimed frames without the aimed-at marker (pair pass not counted)
  int pair_frames = 0;  // shot by the pair pass
  int pair_frames_used = 0;  // of those, showing two or more markers
  std::vector<std::string> gcps_never_seen;  // by the aimed passes
};

// Why a survey stopped, for the message that says what to do.
enum class SurveyProblem {
  kNoCoarseMount,  // the sweep found too few markers, or they disagree
  kTooFewGcps,     // fewer than 3 GCPs' markers in the aimed passes
};

class GcpSurveyError : public std::runtime_error {
 public:
  GcpSurveyError(SurveyProblem problem, const std::string& what)
      : std::runtime_error(what), problem_(problem) {}
  SurveyProblem problem() const { return problem_; }

 private:
  SurveyProblem problem_;
};

// Runs the survey of one camera. Throws GcpSurveyError (message naming the camera, what was
// found and what to check), std::invalid_argument on bad inputs, and whatever shoot throws.
GcpSurveyResult SurveyGcps(const SurveyCamera& camera, const std::vector<SurveyGcp>& gcps,
                           const ShootFunction& shoot, const GcpSurveyOptions& options,
                           const ProgressFunction& progress = {});

// How many frames of these observations show two or more markers.
int FramesWithSeveralMarkers(const std::vector<GcpObservation>& observations);

// One camera's entry of the calibration file (CalibrationToJson) with the survey's counts.
nlohmann::json SurveyCalibrationJson(const GcpSurveyResult& result);

}  // namespace icewatch::measure
