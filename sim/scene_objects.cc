#include "sim/scene_objects.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

namespace icewatch::sim {

Eigen::Vector3d GcpBoard::MarkerCorner(int k) const {
  const double h = 0.5 * marker_m;
  static constexpr int kSx[4] = {-1, 1, 1, -1};
  static constexpr int kSy[4] = {-1, -1, 1, 1};
  return centre + h * kSx[k & 3] * right + h * kSy[k & 3] * down;
}

std::vector<GcpBoard> MakeGcpBoards(const Scenario& scenario) {
  Eigen::Vector3d cams = Eigen::Vector3d::Zero();
  for (const auto& c : scenario.cameras) cams += c.enu;
  cams /= std::max<std::size_t>(1, scenario.cameras.size());
  std::vector<GcpBoard> boards;
  for (std::size_t i = 0; i < scenario.gcps.size(); ++i) {
    GcpBoard b;
    b.marker_id = static_cast<int>(i);
    b.centre = scenario.gcps[i].truth_enu;  // where the board really stands, not the survey
    Eigen::Vector3d n = cams - b.centre;
    n.z() = 0.0;
    if (n.norm() < 1e-6) n = Eigen::Vector3d::UnitY();
    b.normal = n.normalized();
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    b.right = (-b.normal).cross(up).normalized();
    b.down = -up;
    const double above = b.centre.z() - scenario.surface_up_m;
    b.panel_m = std::clamp(2.0 * above - 0.1, 0.3, 1.0);
    b.marker_m = 0.65 * b.panel_m;  // a quiet zone over one cell wide: detectors need it
    boards.push_back(b);
  }
  return boards;
}

cv::Mat MarkerCells(int marker_id) {
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Mat img;
  cv::aruco::drawMarker(dict, marker_id % 50, 6, img, 1);
  cv::Mat cells;
  cv::threshold(img, cells, 127, 1, cv::THRESH_BINARY);
  return cells;
}

std::vector<BoxObject> MakeBoxes(const Scenario& scenario, const std::vector<GcpBoard>& boards) {
  std::vector<BoxObject> boxes;
  static const Eigen::Vector3f kColours[] = {
      {70, 80, 95}, {60, 60, 140}, {150, 150, 150}, {40, 90, 120}, {110, 100, 90}};
  for (std::size_t i = 0; i < scenario.landmarks.size(); ++i) {
    const auto& l = scenario.landmarks[i];
    BoxObject b;
    const double h = 0.5 * l.width_m;
    b.min = Eigen::Vector3d(l.enu.x() - h, l.enu.y() - h, l.enu.z());
    b.max = Eigen::Vector3d(l.enu.x() + h, l.enu.y() + h, l.enu.z() + l.height_m);
    b.bgr = kColours[i % 5];
    boxes.push_back(b);
  }
  for (const auto& board : boards) {
    // The post: from the surface up to the panel's lower edge, just behind the panel.
    BoxObject b;
    const double h = 0.5 * board.post_width_m;
    const Eigen::Vector3d base = board.centre - board.normal * (h + 0.01);
    b.min = Eigen::Vector3d(base.x() - h, base.y() - h, scenario.surface_up_m);
    b.max = Eigen::Vector3d(base.x() + h, base.y() + h, board.centre.z() - 0.5 * board.panel_m);
    b.bgr = Eigen::Vector3f(45, 50, 55);
    if (b.max.z() > b.min.z()) boxes.push_back(b);
  }
  return boxes;
}

bool IntersectBox(const BoxObject& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                  double* t, Eigen::Vector3d* normal) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  int axis = -1;
  double sign = 0.0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < box.min[a] || o[a] > box.max[a]) return false;
      continue;
    }
    const double inv = 1.0 / d[a];
    double ta = (box.min[a] - o[a]) * inv;
    double tb = (box.max[a] - o[a]) * inv;
    double s = -1.0;  // entering through the min face: normal -axis
    if (ta > tb) {
      std::swap(ta, tb);
      s = 1.0;
    }
    if (ta > t0) {
      t0 = ta;
      axis = a;
      sign = s;
    }
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  if (axis < 0) return false;  // origin inside the box
  *t = t0;
  *normal = Eigen::Vector3d::Zero();
  (*normal)[axis] = sign;
  return true;
}

}  // namespace icewatch::sim
