// The accuracy benchmark (issue 5): the full pipeline in-process with the simulated cameras on
// every ice epoch of a scenario (calibration from GCPs, a patrol planned from the shoreline,
// reference keyframes, per station move + render + segment + refine + triangulate, merge), scored
// against the truth polygons. The measuring side gets only SiteKnowledge, reported poses and
// frames; the scorer (ScoreIceMap, edge_ptz_limit) reads the truth.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/sim_calibration.h"
#include "measure/ice_map.h"
#include "measure/patrol_plan.h"
#include "measure/roll_selfcal.h"
#include "measure/station_pipeline.h"
#include "sim/scenario.h"

namespace icewatch::bench {

struct AccuracyOptions {
  measure::PipelineMethod method = measure::PipelineMethod::kStereoRefined;
  unsigned seed = 1;
  double gsd_m = 0.05;          // patrol GSD at the station aim points
  int max_stations = 40;
  // The patrol's shore pass (PatrolPlanOptions.shore_radial_gsd_m), 0: none. On reservoir-a it
  // takes 2026-12-05's edge RMSE from 11-12.5 m to 0.2-0.5 m, with the map's vote resolution
  // (bench/ACCURACY_NOTES.md finding 24).
  double shore_radial_gsd_m = 0.3;
  int keyframe_captures = 4;    // reference frames per station and camera (alternating approach)
  double bev_cell_m = 0.25;
  int max_epochs = -1;          // < 0: every ice epoch
  double edge_sample_m = 0.5;   // truth-edge sampling step
  double shore_exclusion_m = 1.0;  // truth edge this close to the shoreline is the shore, not an edge
  SimCalibrationOptions calibration;
  measure::StationPipelineOptions pipeline;
  // Per-camera roll from the patrol's stereo anchors (stereo methods; bench/ACCURACY_NOTES.md
  // finding 11).
  bool roll_selfcal = true;
  measure::RollSelfCalOptions roll;
  // Site memory (issue 18): the patrol of the first epoch records each station's open-water
  // appearance when the installer would declare the surface open at commissioning: the bench
  // stands in for that look at the lake with the first epoch's polygons (none: open). Later
  // patrols segment with those references (measure/segmentation_cues.h).
  bool open_water_references = true;
  bool verbose = false;  // progress on stderr
  // Scorer diagnostics: when set, per epoch <prefix><epoch>_edge.csv (truth-edge samples and
  // their distances) and <prefix><epoch>_map.txt (header + raw BEV raster).
  std::string diagnostics_prefix;
  // With diagnostics_prefix: also every station's frames as <prefix><epoch>_<station>_<camera>_
  // {frame,roi,mask,truth}.png (frame BGR; ROI 255 inside; pipeline mask x 100, truth x 60), so one
  // frame's segmentation can be replayed offline.
  bool dump_frames = false;
  // Scorer diagnostic: every view's measured pose and intrinsics replaced by the true camera's
  // before the merge, so the figures show what the segmentation and the fusion alone allow.
  bool oracle_poses = false;
  // Scorer diagnostic: the GCP calibration replaced by the scenario's true mount offsets and
  // intrinsics, so the figures show what per-move pointing noise and refinement alone leave.
  bool oracle_calibration = false;
  void Check() const;
};

struct FrameScore {
  std::string from;
  double truth_area_m2 = 0.0;
  double area_m2 = 0.0;
  double area_abs_error_m2 = 0.0;
  double edge_rmse_m = 0.0;
  double edge_p95_m = 0.0;
  double edge_ptz_limit_m = 0.0;
  double coverage = 0.0;
  double seconds = 0.0;  // measuring side only (pipeline + merge), not rendering
  int edge_samples = 0;
  int stations = 0;
  double render_seconds = 0.0;
};

struct AccuracyReport {
  std::string scenario;
  std::string method;
  std::vector<FrameScore> frames;
  double reservoir_area_m2 = 0.0;
  double max_area_abs_error_m2 = 0.0;
  double max_area_error_pct_of_reservoir = 0.0;
  double median_edge_rmse_m = 0.0;
  std::vector<SimCameraCalibration> calibrations;
  measure::PatrolPlan plan;
};

AccuracyReport RunAccuracy(const sim::Scenario& scenario, const AccuracyOptions& options);

// The scorer's view of one map against one epoch's truth.
struct EdgeScore {
  double rmse_m = 0.0;
  double p95_m = 0.0;
  int samples = 0;
};
// Distances from the true ice edge (sampled every step_m inside the reservoir, farther than
// shore_exclusion_m from the shoreline) to the map's 0.5 contour of the fused ice probability.
EdgeScore ScoreEdge(const measure::IceMap& map, const std::vector<sim::Polygon>& truth,
                    const measure::Ring2& shoreline, double step_m, double shore_exclusion_m,
                    std::vector<Eigen::Vector3d>* samples_out = nullptr);  // (e, n, distance)

// {"scenario", "method", "frames": [...], "summary": {...}} exactly as issue 5 specifies.
nlohmann::json AccuracyJson(const AccuracyReport& report);
std::string AccuracyTable(const AccuracyReport& report);

}  // namespace icewatch::bench
