// Upright objects standing on the shore: the scenario's landmarks (boxes) and the GCP targets
// (ArUco boards, DICT_4X4_50, marker id = GCP index). Their geometry is public so tests and
// calibration code can predict where the marker corners are.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "sim/scenario.h"

namespace icewatch::sim {

// A vertical square board. The GCP's true ENU (Gcp::truth_enu) is the board (and marker) centre. Seen from the front,
// `right` points to the viewer's right and `down` is -up; the marker's corner 0 (ArUco
// top-left) is centre - marker_m/2 (right + down). The back of the panel is plain grey.
struct GcpBoard {
  int marker_id = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();  // horizontal, towards the cameras
  Eigen::Vector3d right = Eigen::Vector3d::UnitX();
  Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  double panel_m = 1.0;   // white panel side
  double marker_m = 0.65;  // marker side including its black border (0.65 x panel)
  double post_width_m = 0.08;
  // ENU of marker corner k (0 top-left, 1 top-right, 2 bottom-right, 3 bottom-left, as ArUco).
  Eigen::Vector3d MarkerCorner(int k) const;
};

// Boards face the mean camera position; the panel is at most 1 m and keeps 5 cm of post above
// the surface (panel = min(1, 2 (centre_up - surface_up) - 0.1), at least 0.3 m).
std::vector<GcpBoard> MakeGcpBoards(const Scenario& scenario);

// The marker bits: 6x6 cells (4x4 data + 1 black border), 1 = white.
cv::Mat MarkerCells(int marker_id);

struct BoxObject {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  Eigen::Vector3f bgr = Eigen::Vector3f(120, 120, 120);
};

// Landmarks as upright boxes (width x width footprint, base at their ENU up) and the GCP posts.
std::vector<BoxObject> MakeBoxes(const Scenario& scenario, const std::vector<GcpBoard>& boards);

// Ray (origin o, direction d, not normalised) against an axis-aligned box: entry parameter and
// the face normal; false if missed or behind.
bool IntersectBox(const BoxObject& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                  double* t, Eigen::Vector3d* normal);

}  // namespace icewatch::sim
