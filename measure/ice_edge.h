// The ice/water edge of a segmentation mask as sub-pixel polylines with per-point confidence.
// Only transitions between ice and water count: where ice meets the ROI border (shore, frame
// edge) there is no observable ice edge.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace icewatch::measure {

struct IceEdgeOptions {
  // Sigma (px) of the Gaussian that turns the binary ice mask into a smooth indicator whose 0.5
  // level is the mask's sub-pixel edge.
  double mask_sigma_px = 1.5;
  // Search half-length (px) along the edge normal for the image-gradient maximum (contrast for
  // the confidence, and the position when move_to_gradient).
  double search_px = 2.0;
  // Move each point onto the strongest image step near the mask edge. Off by default: a slush
  // band or snow patch just inside the ice often has the stronger step (measured on simulated
  // frames: 1-4 px off the true edge with it, ~1 px without).
  bool move_to_gradient = false;
  // Image gradient (grey levels per px) that counts as full contrast for the confidence.
  double full_contrast = 12.0;
  // Douglas-Peucker tolerance (px) of the simplification; 0 keeps every point.
  double simplify_px = 0.7;
  // Polylines with fewer points than this (before simplification) are dropped as specks.
  int min_points = 8;

  void Check() const;  // throws std::invalid_argument naming the field
};

struct EdgePolyline {
  std::vector<cv::Point2d> points;  // ordered along the edge, image pixels (u, v)
  std::vector<double> confidence;   // per point, 0..1 (contrast x agreement with the mask)
};

// mask: SegLabel codes (0 outside, 1 water, 2 ice). gray: CV_8U frame of the same size (empty:
// mask-only sub-pixel positions, confidence from the mask alone).
std::vector<EdgePolyline> ExtractIceEdge(const cv::Mat1b& mask, const cv::Mat& gray,
                                         const IceEdgeOptions& options = {});

// Distance (px) from each edge point of `polylines` to the nearest ice/water transition of the
// reference label mask (ref_ice / ref_water codes); used by benchmarks and tests.
std::vector<double> EdgeDistancesToMask(const std::vector<EdgePolyline>& polylines,
                                        const cv::Mat1b& reference, unsigned char ref_ice,
                                        unsigned char ref_water);

}  // namespace icewatch::measure
