// The served ice area of the whole reservoir and its uncertainty (issue 20), from a patrol's ice
// map (measure/ice_map.h):
// - the unobserved part of the reservoir (coverage < 1: cells no view saw) estimated from the
//   ice state of the observed cells around each unobserved region, or from the previous
//   patrol's map where that saw it, each region with its own sigma;
// - the area's sigma from the error sources that dominate (DESIGN.md section 3, error model):
//   where the ice/water boundary runs, each camera locates it to s_n (pointing and registration
//   residuals, the mask's edge near it, the water level); a view's pointing error shifts all of
//   the boundary it carries, so s_n x length adds up linearly over a correlation length and in
//   quadrature between such pieces; plus the unobserved estimate's sigma.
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
  // The mask's edge against the true edge near it, pixels (1 sigma, added in quadrature to each
  // view's col_px / row_px): segmentation_quality puts the median signed edge offset of refined
  // masks at -0.24..+0.08 px and their spread near half a pixel (station_pipeline.h).
  double segmentation_px = 0.5;
  // A view's pointing error is one offset for all of the boundary it carries: s_n x length adds
  // linearly within a square tile of this side (m) and in quadrature between tiles. About the
  // ground width of a zoomed patrol view at mid range.
  double correlation_length_m = 30.0;
  void Check() const;  // throws std::invalid_argument naming the field
};

struct AreaUncertainty {
  double edge_length_m = 0.0;        // ice/water boundary inside the reservoir
  double edge_sigma_m2 = 0.0;        // pointing, registration and segmentation along it
  double median_normal_sigma_m = 0.0;  // median s_n along the boundary
  int unseen_edge_cells = 0;         // boundary cells no view's mask covers (not counted)
  double random_sigma_m2 = 0.0;      // the triangulated points' own (EdgeAreaSigma)
  double unobserved_sigma_m2 = 0.0;  // UnobservedEstimate::sigma_m2
  double total_sigma_m2 = 0.0;       // the three in quadrature
};

// observations: the views that voted in the map (their error models, with an absolute pose's
// smaller depression sigma); random_sigma_m2 and unobserved_sigma_m2 are passed through.
AreaUncertainty EstimateAreaUncertainty(const IceMap& map,
                                        const std::vector<IceObservation>& observations,
                                        double surface_up_m, double random_sigma_m2,
                                        double unobserved_sigma_m2,
                                        const EdgeUncertaintyOptions& options = {});

// The views of a patrol's stations as MergePatrol fuses them (masks shared, not copied).
std::vector<IceObservation> PatrolObservations(const std::vector<StationResult>& stations,
                                               const std::vector<PipelineCamera>& cameras);

}  // namespace icewatch::measure
