// The per-station measurement pipeline (issue 5): for each camera of a patrol station, the
// reservoir ROI from the surveyed shoreline, pose refinement against the station's reference
// keyframe, ice segmentation, the sub-pixel ice edge; then stereo triangulation of each camera's
// edge in the other camera's mask, whose anchors correct each frame's residual depression.
// The patrol's merge (MergePatrol) fuses every station on the shoreline-bounded BEV ice map.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "measure/calibration.h"
#include "measure/edge_triangulation.h"
#include "measure/ice_edge.h"
#include "measure/ice_map.h"
#include "measure/marker_anchor.h"
#include "measure/mask_edge_refine.h"
#include "measure/registration.h"
#include "measure/segmentation.h"
#include "measure/shoreline_fit.h"

namespace icewatch::measure {

enum class PipelineMethod {
  kMono,           // each camera's mask projected monocularly at its reported pose
  kStereo,         // + depression corrections from stereo edge anchors
  kStereoRefined,  // + pan/tilt/roll refinement against per-station reference keyframes
};
const char* PipelineMethodName(PipelineMethod method);
// "mono", "stereo", "stereo-refined"; nullopt otherwise.
std::optional<PipelineMethod> ParsePipelineMethod(const std::string& name);

struct PipelineCamera {
  std::string id;
  Eigen::Vector3d center_in_enu = Eigen::Vector3d::Zero();
  LensDatasheet lens;
  CameraCalibration calibration;
  ViewErrorModel error;  // residual errors after refinement (weights, search bounds)
  // The site's surveyed GCP targets: those a frame shows anchor its pointing (marker_anchor.h).
  std::vector<SurveyedMarker> markers;
};

struct StationPipelineOptions {
  PipelineMethod method = PipelineMethod::kStereoRefined;
  // Small ice shares (a shore band seen from afar, a few floes) are a split too: the 1 % / 0.2 %
  // defaults dropped them whole (bench/ACCURACY_NOTES.md); the colour and separation tests still
  // guard open water.
  SegmentationOptions segmentation = [] {
    SegmentationOptions o;
    o.min_cluster_fraction = 0.002;
    o.min_component_fraction = 0.0005;
    return o;
  }();
  // The clustering's boundary is moved onto the colour step at full resolution (about a pixel:
  // a metre at the far shore). ice_share 0.55: `segmentation_quality --refine-share S` puts the
  // median signed edge offset of grey / snow / grey-glare frames at +0.43 / +0.14 / +0.29 px for
  // 0.5 and +0.08 / -0.24 / -0.05 px for 0.6 (unrefined: +0.99 / -0.29 / +0.53 px).
  bool refine_mask_edge = true;
  MaskEdgeRefineOptions mask_edge = [] {
    MaskEdgeRefineOptions o;
    o.ice_share = 0.55;
    return o;
  }();
  IceEdgeOptions edge;
  // Corrections larger than a few sigmas of the head's pointing noise are registration
  // failures, not pointing; half resolution keeps a station within the time budget.
  RegistrationOptions registration = [] {
    RegistrationOptions o;
    o.max_correction_deg = 0.3;
    o.finest_level = 1;
    o.max_iterations = 40;
    o.feature_fallback = false;
    return o;
  }();
  EdgeTriangulationOptions triangulation;
  int roi_step_px = 4;          // the ROI is ray-cast on this pixel grid, then upsampled
  double roi_erode_px = 2.0;    // keeps the shoreline's own pixels out of the segmentation
  double land_margin_m = 3.0;   // land for registration: this far outside the shoreline
  // ... and at least this angle (pixels: the angle times fy) from the shoreline as the keyframe's
  // reported pose projects it: that pose is off by the head's pointing (0.05 deg per move), and a
  // zoomed shore view's 3 m are a few pixels, so the land mask would take in the surface's first
  // rows, which change with the ice, and turn the registration. Degrees, >= 0; twice the heads'
  // pointing noise; 0: land_margin_m only (bench/ACCURACY_NOTES.md finding 26).
  double keyframe_land_margin_deg = 0.1;
  double max_depression_correction_deg = 0.25;  // larger stereo corrections are not trusted
  int min_correction_samples = 15;
  int stereo_iterations = 2;    // A corrects from B and B from A, repeated
  // BuildKeyframe: the keyframe's pose fitted to the surveyed shoreline in its image (absolute,
  // sub-pixel) after the mean of its captures (relative to the reported pose, 0.05 deg / sqrt(K)).
  bool keyframe_shoreline_fit = true;
  // A keyframe's fit whose residual rms exceeds this (px) is not used (0: no limit): good fits
  // sit at about 0.3 px, and a fit over 1 px had moved a keyframe's depression by several
  // hundredths of a degree (bench/ACCURACY_NOTES.md finding 24). Pixels, >= 0.
  double keyframe_fit_max_rms_px = 1.0;
  ShorelineFitOptions shoreline_fit;
  // A frame registered to such a keyframe has an absolute depression good to about this (the fit's
  // own sigma is smaller, but the calibration's focal scale moves the rows away from the shore):
  // it is not corrected from the stereo anchors, and its monocular ranges are weighted by it.
  double absolute_depression_sigma_deg = 0.01;
  // A frame without an accepted refinement (no keyframe, or registration failed, e.g. in fog) is
  // fitted to the shoreline itself; its surface at the shore may be ice or slush, not open water
  // (-0.005 / -0.007 deg on snow, clear or in fog, in shoreline_fit_sim_test: still ~10x better
  // than the head's pointing). Degrees, > 0 (bench/ACCURACY_NOTES.md finding 20).
  bool frame_shoreline_fit = true;
  double frame_absolute_depression_sigma_deg = 0.008;
  // Its azimuth prior: the head's per-move repeatability (a keyframe's mean pose is better).
  double frame_azimuth_prior_deg = 0.05;
  // A frame that did not register to its station's keyframe starts from its reported pose shifted
  // as the keyframe's was (the calibration's error at that pose), before its own fit.
  bool unregistered_from_keyframe = true;
  // A keyframe, and a frame that did not register, that shows a surveyed GCP marker takes its
  // azimuth and depression from the marker (after the shoreline fit, which still gives the roll).
  bool marker_anchor = true;
  MarkerAnchorOptions marker_anchor_options;
  void Check() const;           // throws std::invalid_argument naming the field
};

// One camera's frame at a station as the camera delivered it.
struct StationFrame {
  int camera = 0;  // index into the pipeline cameras
  cv::Mat image;   // BGR 8UC3
  double pan_deg = 0.0, tilt_deg = 0.0, zoom = 0.0;  // reported
};

struct StationTimings {
  double roi_s = 0.0, refinement_s = 0.0, segmentation_s = 0.0, edge_s = 0.0,
         correspondence_s = 0.0;  // stereo (correspondence + triangulation)
  double Total() const { return roi_s + refinement_s + segmentation_s + edge_s + correspondence_s; }
};

struct StationCameraResult {
  int camera = 0;
  CameraView reported_view;  // from the reported pose and the calibration
  CameraView view;           // after refinement and depression correction
  cv::Mat1b roi;             // 255 = reservoir surface
  cv::Mat1b mask;            // SegLabel (empty once PackMasks held it in packed_mask)
  std::shared_ptr<const RunLengthMask> packed_mask;  // the mask, lossless (PackMasks), or null
  SegmentationStats segmentation;
  std::vector<EdgePolyline> edges;
  std::optional<PoseCorrection> refinement;
  std::optional<ShorelineFitResult> shoreline_fit;  // the frame's own fit (frame_shoreline_fit)
  std::optional<MarkerAnchorResult> marker_anchor;  // the frame's own anchor (marker_anchor)
  // > 0: fitted to the shoreline (its own frame, or its keyframe), so the depression is absolute to
  // this sigma (ErrorOf); 0: relative to the reported pose.
  double absolute_depression_sigma_deg = 0.0;
  double depression_correction_deg = 0.0;
  int correction_samples = 0;
  TriangulatedEdge triangulated;  // this camera's edge triangulated with the other camera
};

struct StationResult {
  std::string station;
  std::vector<StationCameraResult> cameras;
  StationTimings timings;
};

// ROI (255 = the pixel's ground point is inside the shoreline) and static land (255 = ground
// point more than land_margin_m outside it) of a view, ray-cast every step_px pixels.
void ReservoirMasks(const CameraView& view, const Ring2& shoreline, double surface_up_m,
                    int step_px, double land_margin_m, cv::Mat1b* roi, cv::Mat1b* land);

// A view's error model: its camera's, with the smaller depression sigma of an absolute pose.
ViewErrorModel ErrorOf(const PipelineCamera& camera, const StationCameraResult& view);

// Processes one station. keyframes: used for refinement (kStereoRefined) when one is stored
// for (station, camera); may be null. appearance: the station's open-water references, given to
// the segmentation (measure/segmentation_cues.h) when one is stored for (station, camera); may
// be null.
StationResult ProcessStation(const std::string& station, const std::vector<StationFrame>& frames,
                             const std::vector<PipelineCamera>& cameras, const Ring2& shoreline,
                             double surface_up_m, const KeyframeStore* keyframes,
                             const StationPipelineOptions& options,
                             const AppearanceStore* appearance = nullptr);

// Records every camera's whole surface of a station measured while the surface is known to be
// open water (at commissioning in autumn, declared by the installer) as that station's
// open-water reference. Frames whose ROI is too small to segment are skipped.
void RecordOpenWater(const StationResult& station, const std::vector<PipelineCamera>& cameras,
                     AppearanceStore* appearance);

// The stereo stage of ProcessStation: each camera's edge triangulated in the other camera's
// mask, whose anchors correct each view's depression (stereo_iterations rounds). Starts from
// each view's pose without its previous depression correction, so it can be re-run after the
// views change (e.g. SelfCalibrateRoll). No-op with fewer than two cameras.
void CorrectDepressionFromStereo(const std::vector<PipelineCamera>& cameras, double surface_up_m,
                                 const StationPipelineOptions& options, StationResult* station);

// Reference keyframe of one station and camera from K frames taken on separate moves: the first
// is the image, its pointing is the reported one corrected by the mean registered offset of all
// K (the per-move pointing errors average out; approach from alternating directions to cancel
// backlash too); then, with keyframe_shoreline_fit, that pointing fitted to the shoreline in
// the first frame (kept only if the fit is accepted; `fit`, if given, receives it); then, with
// marker_anchor, its azimuth and depression from the GCP markers it shows (`anchor` receives
// that). Returns nullopt if no frame registers.
std::optional<KeyframeStore::Keyframe> BuildKeyframe(const std::vector<StationFrame>& frames,
                                                     const PipelineCamera& camera,
                                                     const Ring2& shoreline, double surface_up_m,
                                                     const StationPipelineOptions& options,
                                                     ShorelineFitResult* fit = nullptr,
                                                     MarkerAnchorResult* anchor = nullptr);

// Holds every camera's mask of the station run-length encoded (packed_mask) and releases the
// full-size one: what the patrol keeps until its merge (a daemon patrol of 60 views held 120 MB
// of 1080p masks). Lossless; the stereo step, MergePatrol and the area uncertainty read either.
void PackMasks(StationResult* station);
// The camera's mask, decoded when packed (a fresh full-size image then).
cv::Mat1b MaskOf(const StationCameraResult& camera);

// Fuses all stations on the BEV ice map.
IceMap MergePatrol(const std::vector<StationResult>& stations,
                   const std::vector<PipelineCamera>& cameras, const Ring2& shoreline,
                   double surface_up_m, const IceMapOptions& options = {});

}  // namespace icewatch::measure
