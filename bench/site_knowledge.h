// What the measuring side may know of a simulated site (DESIGN.md section 7): what a user knows
// of a real one. Built from a scenario in one place so the boundary is visible: origin, surface
// level, shoreline, camera positions (RTK), sensor + lens datasheet, tilt range, GCP coordinates.
// Never the truth mount, the ice, or the PTZ error fields.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "measure/camera_model.h"
#include "measure/georef.h"
#include "sim/scenario.h"

namespace icewatch::bench {

struct SiteCamera {
  std::string id;
  Eigen::Vector3d center_in_enu = Eigen::Vector3d::Zero();
  measure::LensDatasheet lens;
  double tilt_min_deg = -90.0;  // datasheet range of the head
  double tilt_max_deg = 90.0;
};

struct SiteGcp {
  std::string id;
  int marker_id = 0;  // the ArUco id printed on the target
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();
};

struct SiteKnowledge {
  std::string name;
  measure::Wgs84 origin;
  double surface_up_m = 0.0;
  measure::Ring2 shoreline;  // CCW
  double reservoir_area_m2 = 0.0;
  std::vector<SiteCamera> cameras;
  std::vector<SiteGcp> gcps;
};

SiteKnowledge SiteKnowledgeFromScenario(const sim::Scenario& scenario);

}  // namespace icewatch::bench
