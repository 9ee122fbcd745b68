// Automatic patrol planning from the shoreline: a set of stations (ground aim points on the
// reservoir) that both cameras look at together, each camera zoomed to a target ground sampling
// distance at the aim point, chosen greedily to cover the reservoir and ordered to keep the
// heads' travel short.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "measure/calibration.h"
#include "measure/camera_model.h"
#include "measure/georef.h"

namespace icewatch::measure {

struct PatrolCamera {
  std::string id;
  Eigen::Vector3d center_in_enu = Eigen::Vector3d::Zero();
  LensDatasheet lens;
  CameraCalibration calibration;
  double tilt_min_deg = -90.0;
  double tilt_max_deg = 90.0;
};

struct PatrolPlanOptions {
  double gsd_m = 0.05;            // lateral GSD at the aim point
  double sample_spacing_m = 4.0;  // coverage check grid on the reservoir
  double candidate_spacing_m = 0.0;  // aim-point grid; 0: a quarter of the frame width at gsd_m
  double image_margin = 0.04;     // share of the frame kept free at each border
  double max_gsd_factor = 3.0;    // a point counts as covered only at GSD <= this x gsd_m
  // ... and only where a pixel's footprint along the line of sight (lateral GSD / sin of the
  // depression) is at most this; 0 disables. Low cameras see far water at grazing angles.
  double max_radial_gsd_m = 1.5;
  double min_depression_deg = 0.3;  // rays flatter than this are not used (horizon)
  int max_stations = 40;
  double min_gain = 0.002;  // stop when a station adds less than this share of the reservoir
  // Shore pass (0 disables): stations added after the cover above until every point
  // shore_offset_m inside the shoreline (every shore_spacing_m along it) is seen by a camera
  // whose pixel footprint along the line of sight there is at most shore_radial_gsd_m. Why: a
  // strip of open water between shore ice and the shore (a shore lead, 1-5 m wide) is a pixel
  // or less in a far view zoomed for gsd_m (the radial footprint at 250 m from 9 m up is 28x the
  // lateral one), so no segmentation can see it there.
  double shore_radial_gsd_m = 0.0;
  double shore_offset_m = 3.0;
  double shore_spacing_m = 4.0;
  int max_shore_stations = 40;
  void Check() const;       // throws std::invalid_argument naming the field
};

struct StationPose {
  int camera = 0;  // index into the cameras
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
  double zoom = 0.0;
  double gsd_m = 0.0;  // achieved lateral GSD at the aim point
};

struct Station {
  std::string name;  // "s01", "s02", ... in patrol order
  Eigen::Vector2d target_en = Eigen::Vector2d::Zero();
  std::vector<StationPose> poses;  // one per camera that can aim there
  bool shore = false;              // added by the shore pass
};

struct PatrolPlan {
  std::vector<Station> stations;
  double stereo_coverage = 0.0;  // share of the reservoir samples seen by two cameras
  double any_coverage = 0.0;     // by at least one camera
  double travel_deg = 0.0;       // summed max(|dpan|, |dtilt|) over cameras along the order
  // Shore pass: share of the shore points seen at shore_radial_gsd_m (0 when it is off).
  double shore_coverage = 0.0;
  int shore_stations = 0;
};

PatrolPlan PlanPatrol(const Ring2& shoreline, double surface_up_m,
                      const std::vector<PatrolCamera>& cameras,
                      const PatrolPlanOptions& options = {});

// Point-in-polygon (even-odd) for a ring.
bool PointInRing(const Ring2& ring, const Eigen::Vector2d& p);

}  // namespace icewatch::measure
