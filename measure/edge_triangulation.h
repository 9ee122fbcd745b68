// Stereo triangulation of the ice edge (DESIGN.md section 4). For each edge pixel of camera A,
// its ground ray is a line on the surface plane; projected into camera B it is an image line.
// Walking that line in B's ice mask, the ice/water transition nearest to A's monocular estimate
// is the same physical edge point; B's bearing there and A's bearing give the point. Points B
// cannot confirm fall back to A's monocular ground point, flagged and with its larger covariance.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <opencv2/core.hpp>
#include <vector>

#include "measure/ice_edge.h"
#include "measure/ptz_pose.h"
#include "measure/segmentation.h"

namespace icewatch::measure {

// One camera's measurement noise (1 sigma), used for search bounds and covariances.
struct ViewErrorModel {
  double bearing_deg = 0.01;     // residual azimuth error after refinement
  double depression_deg = 0.02;  // residual depression error after refinement
  double col_px = 0.3;           // edge location across the line of sight (columns)
  double row_px = 0.3;           // edge location in rows
  double height_m = 0.02;        // water level / camera height uncertainty
  void Check() const;
};

enum class TriangulationMethod {
  kExactRays,   // exact ENU bearings of both pixels, least-squares ray intersection (default)
  kLawOfSines,  // the study's reference: pixel yaw = azimuth + atan((u - u0)/fx), law of sines
};

struct EdgeTriangulationOptions {
  TriangulationMethod method = TriangulationMethod::kExactRays;
  // Search along A's ground ray: +- this many sigmas of A's monocular range, clamped.
  double search_sigmas = 4.0;
  double min_search_m = 3.0;
  double max_search_m = 150.0;
  // Sampling step along the projected line in B (pixels).
  double step_px = 0.5;
  // Gaussian sigmas (px) applied to B's ice indicator: its 0.5 level is the sub-pixel edge.
  // Wider along rows: at long range edges run nearly horizontally through the image and the
  // binary mask turns them into long stairs; averaging along the row recovers sub-pixel rows.
  double mask_sigma_px = 1.0;
  double mask_sigma_along_rows_px = 4.0;
  // Intersection angles below this give no stereo fix (monocular fallback).
  double min_gamma_deg = 2.0;
  // A stereo fix further than this many sigmas of A's monocular range from it is rejected.
  double max_mono_disagreement_sigmas = 6.0;
  bool allow_mono_fallback = true;
  // Exact mode: blend the stereo range along A's ray with A's monocular range by their
  // variances (A's depression error model). Off: pure two-camera fix.
  bool fuse_mono_range = true;
  void Check() const;
};

enum class EdgePointSource { kStereo, kMono };

struct TriangulatedEdgePoint {
  Eigen::Vector2d point_en = Eigen::Vector2d::Zero();    // on the surface plane
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  // m^2
  EdgePointSource source = EdgePointSource::kMono;
  double weight = 0.0;      // 1 / trace(covariance), times the edge confidence
  double confidence = 0.0;  // A's edge confidence
  Eigen::Vector2d pixel_a = Eigen::Vector2d::Zero();
  Eigen::Vector2d pixel_b = Eigen::Vector2d::Zero();  // valid for kStereo
  double mono_range_m = 0.0;                          // A's monocular horizontal range
  double stereo_range_m = 0.0;  // horizontal range from A of the stereo fix (kStereo)
  double gamma_deg = 0.0;       // intersection angle (kStereo)
};

struct TriangulatedEdge {
  std::vector<std::vector<TriangulatedEdgePoint>> polylines;  // ordered as A's polylines
  int stereo_points = 0;
  int mono_points = 0;
  int dropped_points = 0;  // no ground point (above the horizon) or mono fallback disabled
  // Weighted median A depression error implied by the pure stereo ranges (vs mono), radians:
  // add it to A's depression to make A's monocular projection agree with the anchors.
  double depression_correction_a_rad = 0.0;
  int correction_samples = 0;
};

// B's ice mask prepared for the correspondence search: the ice indicator smoothed by the
// options' mask sigmas and normalised by the smoothed validity, so its 0.5 level is the
// sub-pixel ice/water transition and ice next to undecided pixels does not look like an edge.
// Building it is most of a TriangulateEdge call and depends on the mask alone: a caller that
// triangulates against one mask several times builds it once. Stored by tiles: a tile where the
// mask is constant over the blur's support keeps only that mask code (the blur leaves it
// unchanged), the others their blurred values.
class MaskIndicator {
 public:
  MaskIndicator() = default;  // no mask: every point falls back to monocular
  // mask: CV_8U codes 0 undecided/outside, 1 water, 2 ice (SegLabel).
  MaskIndicator(const cv::Mat1b& mask, const EdgeTriangulationOptions& options);

  bool empty() const { return cols_ == 0; }
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  // Built with these options' mask sigmas.
  bool BuiltWith(const EdgeTriangulationOptions& options) const;
  // Smoothed ice indicator (ice_plane) or smoothed validity at pixel (x, y), inside the frame.
  float At(bool ice_plane, int x, int y) const {
    const int s = slot_[static_cast<std::size_t>(y / kTileH) * tiles_x_ + x / kTileW];
    if (s < 0) {
      const int code = -1 - s;
      return ice_plane ? (code == kSegIce ? 1.0f : 0.0f)
                       : (code == kSegIce || code == kSegWater ? 1.0f : 0.0f);
    }
    return (ice_plane ? ice_ : valid_)[static_cast<std::size_t>(s) * kTileW * kTileH +
                                       static_cast<std::size_t>(y % kTileH) * kTileW + x % kTileW];
  }

 private:
  static constexpr int kTileW = 128, kTileH = 32;
  int cols_ = 0, rows_ = 0, tiles_x_ = 0;
  double sigma_x_ = 0.0, sigma_y_ = 0.0;
  std::vector<int> slot_;           // per tile: >= 0 index of its patch, else -1 - mask code
  std::vector<float> ice_, valid_;  // kTileW x kTileH per patch
};

// B's ice mask: CV_8U codes 0 undecided/outside, 1 water, 2 ice (SegLabel).
TriangulatedEdge TriangulateEdge(const std::vector<EdgePolyline>& edges_a, const CameraView& view_a,
                                 const ViewErrorModel& error_a, const CameraView& view_b,
                                 const ViewErrorModel& error_b, const cv::Mat1b& mask_b,
                                 double surface_up_m, const EdgeTriangulationOptions& options = {});
// The same against B's mask indicator, built with the same options.
TriangulatedEdge TriangulateEdge(const std::vector<EdgePolyline>& edges_a, const CameraView& view_a,
                                 const ViewErrorModel& error_a, const CameraView& view_b,
                                 const ViewErrorModel& error_b, const MaskIndicator& indicator_b,
                                 double surface_up_m, const EdgeTriangulationOptions& options);

// Covariance of a monocular ground point: lateral (bearing) and radial (depression, row, water
// level) precision of DESIGN.md section 3 along / across the horizontal line of sight.
Eigen::Matrix2d MonoPointCovariance(const CameraView& view, const ViewErrorModel& error,
                                    const Eigen::Vector2d& point_en, double surface_up_m);

}  // namespace icewatch::measure
