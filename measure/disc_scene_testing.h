// An ice disc on the water plane as synthetic cameras see it: the truth masks and edges of the
// stereo tests (edge_triangulation_test, roll_selfcal_test). Tests only.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <vector>

#include "measure/ice_edge.h"
#include "measure/ptz_pose.h"

namespace icewatch::measure::testing {

// A view from `centre` whose optical axis hits the surface (z = 0) at `target`; no roll,
// intrinsics left to the caller.
inline CameraView AimedView(const Eigen::Vector3d& centre, const Eigen::Vector2d& target) {
  CameraView v;
  v.center_in_enu = centre;
  const Eigen::Vector2d d = target - centre.head<2>();
  v.angles.azimuth_rad = std::atan2(d.x(), d.y());
  v.angles.depression_rad = std::atan2(centre.z(), d.norm());
  return v;
}

// SegLabel mask of `view`: ice (2) inside the disc, water (1) elsewhere below the horizon.
inline cv::Mat1b DiscMask(const CameraView& view, const Eigen::Vector2d& centre, double radius) {
  cv::Mat1b mask(view.intrinsics.height, view.intrinsics.width, static_cast<unsigned char>(0));
  for (int r = 0; r < mask.rows; ++r) {
    for (int c = 0; c < mask.cols; ++c) {
      const GroundHit hit = GroundPointFromPixel(view, {c, r}, 0.0);
      if (!hit.ok()) continue;
      mask(r, c) = (hit.point_in_enu.head<2>() - centre).norm() < radius ? 2 : 1;
    }
  }
  return mask;
}

// The disc's southern half (the side facing cameras south of it) as exact sub-pixel points,
// samples + 1 of them; with a margin >= 0 only those inside the image by that margin.
inline std::vector<EdgePolyline> DiscEdge(const CameraView& view, const Eigen::Vector2d& centre,
                                          double radius, int samples, double margin_px = -1.0) {
  EdgePolyline poly;
  for (int i = 0; i <= samples; ++i) {
    const double t = std::numbers::pi + std::numbers::pi * i / samples;
    const Eigen::Vector2d g = centre + radius * Eigen::Vector2d(std::cos(t), std::sin(t));
    const Projection p = PixelFromEnuPoint(view, {g.x(), g.y(), 0.0});
    if (!p.ok() || (margin_px >= 0.0 && !view.intrinsics.Contains(p.pixel, margin_px))) continue;
    poly.points.emplace_back(p.pixel.x(), p.pixel.y());
    poly.confidence.push_back(1.0);
  }
  return {poly};
}

}  // namespace icewatch::measure::testing
