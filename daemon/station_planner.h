// Stations generated from the shoreline: both cameras aim at the same ground points on a ring
// inset from the shore, spaced by one frame width at the target ground sampling distance, each
// zoomed so the pixel footprint at the point is about gsd_m.
#pragma once

#include <vector>

#include "daemon/config.h"
#include "measure/camera_model.h"

namespace icewatch::daemon {

// The measuring library's lens datasheet of a configured camera (also used by the measurer).
measure::LensDatasheet LensDatasheetOf(const LensConfig& lens);

// Throws std::invalid_argument if the site or cameras cannot give any station. shore_gsd_m > 0
// adds the plan's shore pass (one-camera stations; measure::PatrolPlanOptions).
std::vector<StationConfig> GenerateStations(const SiteConfig& site,
                                            const std::vector<CameraConfig>& cameras, double gsd_m,
                                            int max_stations, double shore_gsd_m = 0.0,
                                            int max_shore_stations = 40);

// Orders stations to keep travel short: greedy nearest-next from the cameras' current
// positions, the cost of a hop being the largest pan/tilt swing any camera makes. Preset-only
// targets (position unknown) cost nothing and keep their order.
std::vector<StationConfig> OrderStations(
    const std::vector<StationConfig>& stations,
    const std::map<std::string, drivers::PtzPosition>& start_positions);

}  // namespace icewatch::daemon
