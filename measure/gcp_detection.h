// Finding the ground-control-point targets (ArUco DICT_4X4_50 markers, marker id = GCP index) in
// one frame, with a sub-pixel marker centre for the calibration.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace icewatch::measure {

struct GcpDetectionOptions {
  // Markers whose mean side is shorter than this are dropped: their corners are unreliable.
  double min_side_px = 10.0;
  // Sub-pixel corner refinement window half-size (px); clipped for small markers.
  int refine_window_px = 5;
  // Only ids below this are GCPs (DICT_4X4_50 has 50 ids).
  int max_marker_id = 50;
  void Check() const;  // throws std::invalid_argument naming the field
};

struct GcpDetection {
  int marker_id = -1;
  // Intersection of the diagonals: the projection of the planar marker's centre (exact under
  // perspective, unlike the mean of the corners).
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  std::array<Eigen::Vector2d, 4> corners_px{};  // ArUco order: TL, TR, BR, BL
  double side_px = 0.0;                         // mean side length
};

// frame: CV_8UC3 (BGR) or CV_8U. One detection per marker id (the largest if repeated), sorted by
// id. Throws std::invalid_argument on an empty frame.
std::vector<GcpDetection> DetectGcpMarkers(const cv::Mat& frame,
                                           const GcpDetectionOptions& options = {});

// Intersection of the lines p0-p2 and p1-p3; the mean of the four if they are parallel.
Eigen::Vector2d DiagonalIntersection(const std::array<Eigen::Vector2d, 4>& corners);

}  // namespace icewatch::measure
