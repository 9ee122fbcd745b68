// The speed benchmark (issue 5): per-stage thread CPU time of one station (two 1080p frames:
// ROI, refinement, segmentation, mask edge refinement, edge, correspondence + triangulation) and of
// one patrol's merge; medians of repeated runs on one thread (the caller sets
// cv::setNumThreads(1)). The station total is ProcessStation's; each stage is re-run alone on the
// inputs it saw there.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "sim/scenario.h"

namespace icewatch::bench {

struct SpeedOptions {
  int repeats = 7;
  double gsd_m = 0.05;
  unsigned seed = 1;
};

struct SpeedReport {
  std::string scenario;
  std::string station;
  std::string epoch;
  int stations = 0;
  int repeats = 0;
  // Medians, milliseconds, for the whole station (both cameras).
  double roi_ms = 0, refinement_ms = 0, segmentation_ms = 0, mask_edge_ms = 0, edge_ms = 0,
         correspondence_ms = 0, station_ms = 0, merge_ms = 0;
};

SpeedReport RunSpeed(const sim::Scenario& scenario, const SpeedOptions& options);
std::string SpeedTable(const SpeedReport& report);
nlohmann::json SpeedJson(const SpeedReport& report);

}  // namespace icewatch::bench
