// Patrol-wide self-calibration of each camera's roll from the stereo edge anchors.
// Why: the GCP calibration solves roll from GCPs put off-centre in narrow zoomed frames, where
// one frame's pointing noise (~0.05 deg) is worth ~1 deg of roll; the residual roll error (a
// tenth of a degree, bench/ACCURACY_NOTES.md finding 11) tilts every view's depression
// error across the frame (d_dep = d_roll * x), which one depression correction per view cannot
// remove. The anchors of all stations of a patrol share the camera's roll: their implied
// depression corrections, regressed on the normalised image column with one intercept per view,
// give the roll correction.
#pragma once

#include <vector>

#include "measure/station_pipeline.h"

namespace icewatch::measure {

struct RollSelfCalOptions {
  int min_anchors = 60;  // stereo anchors of one camera over the patrol
  int min_views = 3;     // views of that camera with >= min_view_anchors anchors
  int min_view_anchors = 8;
  double max_correction_deg = 0.5;  // a larger fitted roll correction is not trusted
  double max_std_error_deg = 0.04;  // the fit's standard error must be below this
  double drift_deg = 0.005;         // per patrol, added to the state's variance
  double trim_sigmas = 3.0;         // anchors further from the fit (robust sigmas) are dropped
  // Fit, correct by step x the fit, re-run the stereo stage; repeated. Why damped: camera A's
  // anchors depend on B's roll too (it tilts A's ray in B's image against B's nearly
  // horizontal edge), so with both cameras corrected at once full steps overshoot; 0.6 x 6
  // rounds settles within ~0.01 deg (bench/ACCURACY_NOTES.md finding 12). step in (0, 1].
  int rounds = 6;
  double step = 0.6;
  // Also a focal length factor per camera from the slope along rows (the GCP calibration's
  // focal scale suffers the same pointing noise); applied only with the roll. Off: the
  // anchors' range errors grow with range, i.e. with the row, and bias the slope
  // (ACCURACY_NOTES finding 11).
  bool solve_focal = false;
  double max_focal_correction = 0.02;
  double max_focal_std_error = 0.002;
  void Check() const;  // throws std::invalid_argument naming the field
};

struct RollFit {
  int camera = 0;
  bool applied = false;              // the views' roll was changed (prior and/or this fit)
  bool measured = false;             // this patrol's anchors gave an accepted fit
  double prior_deg = 0.0;            // from the state (earlier patrols), 0 without
  double roll_correction_deg = 0.0;  // added to the camera's roll in every view, in total
  double std_error_deg = 0.0;        // of the last round's fit (cluster-robust over views)
  bool focal_applied = false;
  double focal_factor = 1.0;     // the views' focal lengths were multiplied by this
  double focal_std_error = 0.0;  // relative, of the last round's fit
  int anchors = 0;               // used in the last round's fit
  int views = 0;
};

// What earlier patrols learnt of each camera's roll (the same mount every patrol). Keep one per
// site across patrols; empty at the start.
struct RollSelfCalState {
  struct Camera {
    bool known = false;
    double roll_correction_deg = 0.0;
    double variance_deg2 = 0.0;
    int patrols = 0;  // patrols whose fit went into it
  };
  std::vector<Camera> cameras;  // by camera index
};

// Fits and applies a roll correction per camera to every view of the patrol, re-running the
// stereo stage of each station after each change. With a state, the roll learnt so far is
// applied first, this patrol's fit measures the rest, and the two are combined by their
// variances into the state and the views. Cameras without enough anchors keep the prior (or
// their roll). Returns one fit per camera index.
std::vector<RollFit> SelfCalibrateRoll(const std::vector<PipelineCamera>& cameras,
                                       double surface_up_m,
                                       const StationPipelineOptions& station_options,
                                       const RollSelfCalOptions& options,
                                       std::vector<StationResult>* stations,
                                       RollSelfCalState* state = nullptr);

// Only step 1 of SelfCalibrateRoll: adds the roll `state` learnt in earlier patrols to every view
// of its camera and re-runs the stereo stage if any changed; no fit, the state unchanged. For a
// measurement that must not wait for this patrol's own fit (the daemon fits after storing, for
// the next patrol). Returns how many cameras' roll changed.
int ApplyLearntRoll(const std::vector<PipelineCamera>& cameras, double surface_up_m,
                    const StationPipelineOptions& station_options, const RollSelfCalState& state,
                    std::vector<StationResult>* stations);

}  // namespace icewatch::measure
