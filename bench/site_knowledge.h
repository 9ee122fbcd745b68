// What the measuring side may know of a simulated site (DESIGN.md section 7): what a user knows
// of a real one. Built from a scenario in one place so the boundary is visible: origin, surface
// level, shoreline, camera positions (RTK), sensor + lens datasheet, tilt range, GCP coordinates,
// and the level gauge's reading per ice epoch (ice[].gauge_up_m, as a real site's gauge gives the
// daemon's site.surface.file). Never the truth mount, the ice, the PTZ error fields, nor the
// survey-truth fields (truth.waterline, gcps[].truth_enu, truth.k1_offset, ice[].truth).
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
  measure::Ring2 shoreline;  // CCW, the surveyed one (scenario reservoir)
  double reservoir_area_m2 = 0.0;
  std::vector<SiteCamera> cameras;
  std::vector<SiteGcp> gcps;  // surveyed (RTK) positions
  // The gauge reading (ENU up of the surface, m) during each scenario ice epoch, by index:
  // ice[e].gauge_up_m, or surface_up_m where the scenario gives none.
  std::vector<double> gauge_up_m;
};

SiteKnowledge SiteKnowledgeFromScenario(const sim::Scenario& scenario);

}  // namespace icewatch::bench
