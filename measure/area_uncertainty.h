// The served ice area of the whole reservoir and its uncertainty (issue 20), from a patrol's ice
// map (measure/ice_map.h):
// - the unobserved part of the reservoir (coverage < 1: cells no view saw) estimated from the
//   ice state of the observed cells around each unobserved region, or from the previous
//   patrol's map where that saw it, each region with its own sigma;
// - the area's sigma from the error sources that dominate (DESIGN.md section 3, error model):
//   where the ice/water boundary runs, each view locates it to its pointing and registration
//   residuals, its mask's offset and the water level, and a view's error shifts all of the
//   boundary it carries (summed per view, views in quadrature); where the views' decisions
//   contradict each other away from the edge (weak evidence); plus the unobserved estimate's
//   sigma (bench/ACCURACY_NOTES.md finding 31).
#pragma once

#include <vector>

#include "measure/edge_triangulation.h"
#include "measure/ice_map.h"
#include "measure/station_pipeline.h"

namespace icewatch::measure {

struct UnobservedOptions {
  // A region whose observed rim is this close to all one class (share of ice <= margin or
  // >= 1 - margin) takes that class.
  double unanimous_margin = 0.05;
  // The sigma of a region's estimate as a share of its area, at least: the class may change
  // inside it unseen (a shore lead along the shore under a sheet of ice, a floe in open water).
  // In [0, 0.5].
  double min_sigma_share = 0.15;
  void Check() const;  // throws std::invalid_argument naming the field
};

struct UnobservedEstimate {
  double area_m2 = 0.0;    // the unobserved part of the reservoir
  double ice_m2 = 0.0;     // its estimated ice
  double sigma_m2 = 0.0;   // of ice_m2 (regions independent, each fully correlated inside)
  double from_previous_m2 = 0.0;  // unobserved area whose class came from the previous map
  int regions = 0;
};

// Unobserved regions (8-connected kCellUnobserved cells) of `map`. Each region's share of ice is
// its rim's (the observed cells touching it): a unanimous rim gives its class, with sigma
// min_sigma_share of the area; a mixed rim gives the rim's share q with sigma sqrt(q (1 - q)),
// or, for the cells `previous` observed (a map of the same raster; null: none), the previous
// class with sigma min_sigma_share. A region with no observed rim is half ice, sigma 0.5.
// The cells' areas are scaled so that the regions sum to reservoir - observed area.
UnobservedEstimate EstimateUnobserved(const IceMap& map, const IceMap* previous,
                                      const UnobservedOptions& options = {});

struct EdgeUncertaintyOptions {
  // Each frame's mask puts the ice edge off the true edge by one offset for the whole frame
  // (its contrast, blur and haze set it), pixels, 1 sigma: segmentation_quality puts the median
  // signed edge offset of refined masks at -0.24..+0.08 px by condition and their spread near
  // half a pixel (station_pipeline.h). In [0, 10].
  double segmentation_px = 0.5;
  // The fusion whose edge this is: its vote weights (vote_resolution_px, single_class_vote_weight,
  // max_range_m) weigh each view's share of the fused edge, as BuildIceMap weighs its votes.
  IceMapOptions fusion;
  // Weak evidence: the views' own decisions are compared on a grid of this spacing (m, > 0;
  // the area of a grid square stands for the cells around its sample).
  double evidence_grid_m = 1.0;
  // A view's pure decision (its mask one class within evidence_pure_px of the sample) that
  // contradicts the map counts as evidence against it only farther from the map's ice edge than
  // this many of the view's own pointing sigmas (nearer, its pose explains it: the edge term).
  // > 0.
  double evidence_edge_sigmas = 3.0;
  int evidence_pure_px = 2;  // >= 1
  void Check() const;  // throws std::invalid_argument naming the field
};

struct AreaUncertainty {
  double edge_length_m = 0.0;          // ice/water boundary inside the reservoir
  double edge_sigma_m2 = 0.0;          // pointing and per-frame mask offsets along it
  double median_normal_sigma_m = 0.0;  // median s_n of the fused edge along the boundary
  int unseen_edge_cells = 0;           // boundary cells no view's mask covers (not counted)
  int edge_views = 0;                  // views that carry some of the boundary
  double random_sigma_m2 = 0.0;        // the triangulated points' own (EdgeAreaSigma)
  double unobserved_sigma_m2 = 0.0;    // UnobservedEstimate::sigma_m2
  // Weak evidence: observed area where the views' own decisions contradict each other beyond
  // what their poses explain (a one-class frame against a split one, two cameras deciding the
  // same water differently), in regions of connected grid squares. Each frame's pure decision
  // counts once, split frames only where any decides, one-class frames (which cannot show a
  // minority class) only where none does. The minority (share q) is right with probability q,
  // so a square errs by its whole area with probability q: sigma sqrt(q) of its area, the
  // squares of a region erring together (linear sum), regions independent (quadrature).
  double contested_area_m2 = 0.0;
  int contested_regions = 0;
  double contested_sigma_m2 = 0.0;
  double total_sigma_m2 = 0.0;  // the four in quadrature
  nlohmann::json Json() const;  // every field, for the served diagnostics
};

// observations: the views that voted in the map (their error models, with an absolute pose's
// smaller depression sigma); random_sigma_m2 and unobserved_sigma_m2 are passed through.
//
// The edge term: the fused edge sits where the views' weighted votes cross one half, so to
// first order it is their edges' weighted mean (BuildIceMap's weights). A view's pointing errors
// (bearing, depression, water level) and its mask's offset shift all of the boundary it carries
// by one amount each: per view, each error's area coefficient is summed (signed: an azimuth
// error turns a closed edge about the camera, which changes little of its area) over the
// boundary with the view's weight share, and the views' terms add in quadrature.
AreaUncertainty EstimateAreaUncertainty(const IceMap& map,
                                        const std::vector<IceObservation>& observations,
                                        double surface_up_m, double random_sigma_m2,
                                        double unobserved_sigma_m2,
                                        const EdgeUncertaintyOptions& options = {});

// The views of a patrol's stations as MergePatrol fuses them (masks, packed or not, shared).
std::vector<IceObservation> PatrolObservations(const std::vector<StationResult>& stations,
                                               const std::vector<PipelineCamera>& cameras);

}  // namespace icewatch::measure
