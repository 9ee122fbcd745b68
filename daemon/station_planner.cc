#include "daemon/station_planner.h"

#include <cmath>
#include <stdexcept>

#include "measure/patrol_plan.h"

namespace icewatch::daemon {

namespace {

double Wrap180(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

double Swing(const drivers::PtzPosition& a, const drivers::PtzPosition& b) {
  return std::max(std::abs(Wrap180(a.pan_deg - b.pan_deg)), std::abs(a.tilt_deg - b.tilt_deg));
}

}  // namespace

measure::LensDatasheet LensDatasheetOf(const LensConfig& lens) {
  measure::LensDatasheet out;
  out.width = lens.width_px;
  out.height = lens.height_px;
  out.pixel_um = lens.pixel_um;
  out.zoom_curve_mm = lens.zoom_curve_mm;
  out.k1 = lens.k1;
  out.k2 = lens.k2;
  return out;
}

// measure::PlanPatrol: stations chosen greedily for stereo coverage of the reservoir at the GSD
// (the plan the accuracy benchmark measures), aimed with each camera's mount offsets (the
// calibration file's, applied to cameras[].mapping at start).
std::vector<StationConfig> GenerateStations(const SiteConfig& site,
                                            const std::vector<CameraConfig>& cameras, double gsd_m,
                                            int max_stations, double shore_gsd_m,
                                            int max_shore_stations) {
  if (site.shoreline_enu.size() < 3 || cameras.empty()) {
    throw std::invalid_argument("generate stations: needs a shoreline and at least one camera");
  }
  std::vector<measure::PatrolCamera> pcams;
  for (const auto& c : cameras) {
    measure::PatrolCamera pc;
    pc.id = c.id;
    pc.center_in_enu = c.position_enu;
    pc.lens = LensDatasheetOf(c.lens);
    pc.calibration.mount.pan_zero_azimuth_deg = c.mapping.pan_zero_azimuth_deg;
    pc.calibration.mount.tilt_offset_deg = c.mapping.tilt_offset_deg;
    pc.calibration.focal_scale_by_zoom = {{0.0, 1.0}};
    pcams.push_back(pc);
  }
  measure::PatrolPlanOptions options;
  options.gsd_m = gsd_m;
  options.max_stations = max_stations;
  options.shore_radial_gsd_m = shore_gsd_m;
  options.max_shore_stations = max_shore_stations;
  const measure::PatrolPlan plan =
      measure::PlanPatrol(site.shoreline_enu, site.surface_up_m, pcams, options);
  std::vector<StationConfig> stations;
  for (const auto& ps : plan.stations) {
    StationConfig st;
    st.name = "gen-" + ps.name;
    for (const auto& pose : ps.poses) {
      StationTarget t;
      t.position = drivers::PtzPosition{Wrap180(pose.pan_deg), pose.tilt_deg, pose.zoom};
      st.targets[cameras[static_cast<size_t>(pose.camera)].id] = t;
    }
    if (!st.targets.empty()) stations.push_back(st);
  }
  if (stations.empty()) {
    throw std::invalid_argument("generate stations: no station of the shoreline is in view");
  }
  return stations;
}

std::vector<StationConfig> OrderStations(
    const std::vector<StationConfig>& stations,
    const std::map<std::string, drivers::PtzPosition>& start_positions) {
  std::vector<StationConfig> rest = stations, out;
  std::map<std::string, drivers::PtzPosition> at = start_positions;
  while (!rest.empty()) {
    size_t best = 0;
    double best_cost = 1e18;
    for (size_t i = 0; i < rest.size(); ++i) {
      double cost = 0;
      for (const auto& [cam, target] : rest[i].targets) {
        auto it = at.find(cam);
        if (target.position && it != at.end()) cost = std::max(cost, Swing(it->second, *target.position));
      }
      if (cost < best_cost - 1e-9) {
        best_cost = cost;
        best = i;
      }
    }
    for (const auto& [cam, target] : rest[best].targets) {
      if (target.position) at[cam] = *target.position;
    }
    out.push_back(rest[best]);
    rest.erase(rest.begin() + static_cast<long>(best));
  }
  return out;
}

}  // namespace icewatch::daemon
