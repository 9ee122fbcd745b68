// Patrol-wide self-calibration of each camera's roll from the stereo edge anchors.
// Why: the GCP calibration solves roll from GCPs put off-centre in narrow zoomed frames, where
// one frame's pointing noise (~0.05 deg) is worth ~1 deg of roll; the residual roll error (0.04
// and 0.17 deg on reservoir-a, bench/ACCURACY_NOTES.md finding 11) tilts every view's depression
// error across the frame (d_dep = d_roll * x), which one depression correction per view cannot
// remove. The anchors of all stations of a patrol share the camera's roll: their implied
// depression corrections, regressed on the normalised image column with one intercept per view,
// give the roll correction.
#pragma once

#include <vector>

#include "measure/station_pipeline.h"

namespace icewatch::measure {

struct RollSelfCalOptions {
  int min_anchors = 60;             // stereo anchors of one camera over the patrol
  int min_views = 3;                // views of that camera with >= min_view_anchors anchors
  int min_view_anchors = 8;
  double max_correction_deg = 0.5;  // a larger fitted roll correction is not trusted
  double max_std_error_deg = 0.02;  // the fit's standard error must be below this
  double trim_sigmas = 3.0;         // anchors further from the fit (robust sigmas) are dropped
  int rounds = 2;                   // fit, correct, re-run the stereo stage; repeated
  // Also a focal length factor per camera from the slope along rows (the GCP calibration's
  // focal scale suffers the same pointing noise); applied only with the roll. Off: on
  // reservoir-a the row slope came out 1.5-2 % the wrong way (the anchors' range errors grow
  // with range, i.e. with the row), and 2027-02-25 got worse (ACCURACY_NOTES finding 11).
  bool solve_focal = false;
  double max_focal_correction = 0.02;
  double max_focal_std_error = 0.002;
  void Check() const;               // throws std::invalid_argument naming the field
};

struct RollFit {
  int camera = 0;
  bool applied = false;
  double roll_correction_deg = 0.0;  // added to the camera's roll in every view (all rounds)
  double std_error_deg = 0.0;        // of the last round's fit
  bool focal_applied = false;
  double focal_factor = 1.0;         // the views' focal lengths were multiplied by this
  double focal_std_error = 0.0;      // relative, of the last round's fit
  int anchors = 0;                   // used in the last round's fit
  int views = 0;
};

// Fits and applies a roll correction per camera to every view of the patrol, re-running the
// stereo stage of each station after each round. Cameras without enough anchors are left as
// they are (applied = false). Returns one fit per camera index.
std::vector<RollFit> SelfCalibrateRoll(const std::vector<PipelineCamera>& cameras,
                                       double surface_up_m,
                                       const StationPipelineOptions& station_options,
                                       const RollSelfCalOptions& options,
                                       std::vector<StationResult>* stations);

}  // namespace icewatch::measure
