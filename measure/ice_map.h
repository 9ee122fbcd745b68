// The ice map of the whole reservoir (DESIGN.md section 5): the classified ground footprints of
// all stations and both cameras fused on a BEV raster bounded by the shoreline, vectorised into
// ice polygons in ENU; area (sub-cell, from the soft fusion), uncertainty, ice fraction,
// coverage, and GeoJSON. Open water gives zero ice, not an error.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "measure/edge_triangulation.h"
#include "measure/georef.h"
#include "measure/ptz_pose.h"

namespace icewatch::measure {

struct IceMapOptions {
  double cell_m = 0.25;              // BEV cell size
  int shoreline_supersample = 4;     // per cell side, for partial shoreline cells
  // Smoothing of each mask before its bilinear sampling. Small: the masks' edges are already
  // refined to a fraction of a pixel, and a wider blur rounds a far view's corners and thin
  // bands by a pixel, half a metre at 300 m. Pixels, > 0 (bench/ACCURACY_NOTES.md finding 21).
  double mask_sigma_px = 0.4;
  double min_valid = 0.3;            // smoothed validity needed for a pixel to vote
  // A view votes with the inverse variance of where it puts the ground (its pose and rows) plus
  // this many pixels' ground footprint: a mask resolves nothing finer than a pixel or two (work
  // resolution, morphology), so near an edge a zoomed view's label outweighs a wide one's. Why:
  // with the pose terms alone, which are the same for every view of a camera at one range, three
  // wide views that see a 3 m shore lead as one mixed pixel outvoted the zoomed view that shows
  // it as 16. Pixels, >= 0; 0: pose and row terms only (bench/ACCURACY_NOTES.md finding 24).
  double vote_resolution_px = 1.5;
  // The vote of a mask that is one class (its segmentation found no split: SegmentationStats.split
  // false) is scaled by this. Such a frame decides its whole ROI from its median, so it cannot
  // show a minority of the other class: in fog, zoomed shore frames with a fogged lead along
  // their bottom rows came out all ice and, zoomed, outweighed the split views that saw the lead.
  // In (0, 1] (bench/ACCURACY_NOTES.md finding 25).
  double single_class_vote_weight = 0.25;
  double simplify_m = 0.15;          // Douglas-Peucker tolerance of the output polygons
  double min_polygon_area_m2 = 2.0;  // smaller ice specks / holes are not output as polygons
  double max_range_m = 2000.0;       // cells farther than this from a camera get no vote from it
  // A cell's share of ice area is its fused probability p stretched around 0.5: p in
  // 0.5 -/+ area_ramp / 2 maps linearly onto 0..1, beyond it the cell is all ice or all water.
  // The soft fusion (area_ramp 1) counts a far camera's minority vote inside a sheet of ice as
  // lost area everywhere (2026-12-05: -1213 m2 against -216 m2 from the hard decision); the ramp
  // keeps the sub-cell interpolation only across the edge, where p is the smoothed masks' mix.
  double area_ramp = 0.5;
  // ... and only across the map's ice/water boundary: a cell farther than this many cells
  // (Chebyshev) from either class counts by its class. Inside a sheet, p between the classes is
  // views that disagree (a wide split frame's false ice under zoomed one-class frames' water),
  // not an edge's mix: on 2027-03-10's open water 330 of 477 m2 of served ice were such cells,
  // outside every polygon (bench/ACCURACY_NOTES.md finding 35). Cells, -1..64; -1: everywhere.
  int area_ramp_cells = 2;
  // Unobserved cells this close to the outside (cells) take their observed neighbours' value.
  int shore_fill_cells = 2;
  void Check() const;
};

// A label image held as runs along each row (lossless): a 1080p segmentation mask of a few
// regions takes tens of kB instead of 2 MB, so a patrol's views can be kept until the merge
// (bench/ACCURACY_NOTES.md finding 35). Random access costs a binary search in the row's runs.
class RunLengthMask {
 public:
  RunLengthMask() = default;
  // Throws std::invalid_argument if the mask is wider than 65535 columns.
  explicit RunLengthMask(const cv::Mat1b& mask);
  bool empty() const { return rows_ == 0 || cols_ == 0; }
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  unsigned char At(int row, int col) const;  // row in [0, rows), col in [0, cols)
  cv::Mat1b Decode() const;                  // the mask, exactly
  std::size_t bytes() const;                 // held, for the logs

 private:
  int rows_ = 0, cols_ = 0;
  std::vector<std::uint32_t> row_begin_;  // rows_ + 1 indices into the runs
  std::vector<std::uint16_t> run_end_;    // a run's exclusive end column
  std::vector<unsigned char> run_value_;
};

// One camera at one station: where it was, how it pointed (refined), and its ice mask.
struct IceObservation {
  CameraView view;
  cv::Mat1b mask;        // 0 undecided/outside, 1 water, 2 ice; size = image size
  // The mask held compactly instead (used when `mask` is empty): BuildIceMap decodes one view
  // at a time, the area uncertainty reads its pixels in place.
  std::shared_ptr<const RunLengthMask> packed_mask;
  bool HasMask() const { return !mask.empty() || (packed_mask && !packed_mask->empty()); }
  int MaskRows() const { return !mask.empty() ? mask.rows : packed_mask ? packed_mask->rows() : 0; }
  int MaskCols() const { return !mask.empty() ? mask.cols : packed_mask ? packed_mask->cols() : 0; }
  // The label at (row, col), inside the mask; HasMask() must hold.
  unsigned char Label(int row, int col) const {
    return !mask.empty() ? mask(row, col) : packed_mask->At(row, col);
  }
  ViewErrorModel error;  // weights the vote by the inverse monocular range variance
  double depression_correction_rad = 0.0;  // e.g. TriangulatedEdge::depression_correction_a_rad
  bool single_class = false;  // the mask is one class by decision (no split), not by content
};

// BEV raster codes.
enum IceMapCell : unsigned char {
  kCellOutside = 0,     // not in the reservoir
  kCellUnobserved = 1,  // in the reservoir, no camera saw it
  kCellWater = 2,
  kCellIce = 3,
};

struct IceMap {
  std::vector<Polygon2> ice_polygons;  // ENU, exterior CCW, holes CW, inside the shoreline
  double reservoir_area_m2 = 0.0;      // shoreline polygon (shoelace)
  double observed_area_m2 = 0.0;
  double ice_area_m2 = 0.0;    // observed ice, sub-cell (soft fusion)
  double area_sigma_m2 = 0.0;  // random part from the edge points' covariances
  double ice_fraction = 0.0;   // ice / observed (0 if nothing observed)
  double coverage = 0.0;       // observed / reservoir
  // BEV raster (IceMapCell); row 0 is the northern edge, column 0 the western edge.
  cv::Mat1b raster;
  cv::Mat1f ice_probability;  // fused soft ice share per cell (0 where unobserved)
  Eigen::Vector2d raster_origin_en = Eigen::Vector2d::Zero();  // NW corner of cell (0, 0)
  double cell_m = 0.0;
  Eigen::Vector2d CellCentre(int row, int col) const;
};

// edges: the triangulated edge points of the patrol (for the area uncertainty; may be empty).
IceMap BuildIceMap(const Ring2& reservoir, double surface_up_m,
                   const std::vector<IceObservation>& observations,
                   const std::vector<TriangulatedEdge>& edges, const IceMapOptions& options = {});

// RFC 7946 FeatureCollection: one Feature with the ice MultiPolygon (WGS84) and the figures.
nlohmann::json IceMapGeoJson(const IceMap& map, const EnuFrame& frame, double surface_up_m);

// Random area uncertainty of a boundary from its edge points: sqrt(sum (s_n,i l_i)^2), with
// s_n,i the point's sigma along its local normal and l_i its share of the polyline's length.
double EdgeAreaSigma(const std::vector<TriangulatedEdge>& edges);

}  // namespace icewatch::measure
