// What stands above the water plane around one camera, by azimuth: the tree line beyond the far
// shore (Appearance::treeline_m) and the landmark boxes. The renderer draws the tree line from it
// in the direct view and, on open water and clear or wet ice, the mirror image of trees and
// landmarks (Appearance::reflection): a ray reflected at the water plane keeps its azimuth, so
// "does the reflected ray pass below the tree top" is one lookup per pixel in this profile.
// Internal to sim/ (render_scene.cc); built once per camera position.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "sim/bev_raster.h"
#include "sim/scene_objects.h"

namespace icewatch::sim {

// Profile resolution: 16384 bins over the full circle, at most 0.035 deg per bin (the
// pseudo-angle below is not uniform in azimuth), 0.18 m at 300 m.
inline constexpr int kSkylineBins = 16384;
inline constexpr float kNoObject = 1e9f;  // distance of an empty bin, metres

// A monotonic stand-in for the azimuth of the horizontal direction (x east, y north), in [0, 4]
// (0 north, 1 east, 2 south, 3 west): a division instead of atan2, per pixel.
inline float PseudoAzimuth(float x, float y) {
  const float s = std::max(std::abs(x) + std::abs(y), 1e-12f);
  const float t = y / s;
  return x >= 0.0f ? 1.0f - t : 3.0f + t;
}
inline int SkylineBin(float x, float y) {
  const int b = static_cast<int>(PseudoAzimuth(x, y) * (kSkylineBins / 4.0f));
  return std::min(b, kSkylineBins - 1);
}
// The unit horizontal direction at the centre of a pseudo-azimuth value (inverse of the above).
Eigen::Vector2d PseudoAzimuthDirection(double a);

struct Skyline {
  Eigen::Vector3d camera_enu = Eigen::Vector3d::Zero();
  // Tree line per bin: horizontal distance from the camera to the tree wall (kNoObject: none),
  // the tree height as a multiple of treeline_m (0.4..1.3: single crowns) and the tint (0 dark
  // conifers .. 1 bare grey-brown deciduous trees).
  std::vector<float> tree_dist_m;
  std::vector<float> tree_scale;
  std::vector<float> tree_tint;
  // Landmarks per bin: the box whose top is seen highest from below the water plane (the mirror
  // camera): its nearest horizontal distance, the height of its top above the water plane, and
  // its colour.
  std::vector<float> box_dist_m;
  std::vector<float> box_top_m;
  std::vector<std::array<float, 3>> box_bgr;
};

// Trees stand where a ray from the camera, having crossed open water, has run 6-18 m (a smooth
// function of the shore point) over land; beyond the classification grid everything is land. A
// ray that crosses no water meets trees 12 m beyond the grid's edge.
Skyline BuildSkyline(const BevGrid& grid, const cv::Mat& shore, const std::vector<BoxObject>& boxes,
                     double surface_up_m, const Eigen::Vector3d& camera_enu);

// Smooth value noise in [-1, 1] over the plane (unit feature size), deterministic in seed.
double ValueNoise(double x, double y, unsigned seed);

}  // namespace icewatch::sim
