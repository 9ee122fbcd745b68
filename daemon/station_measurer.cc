#include "daemon/station_measurer.h"

namespace icewatch::daemon {

// station_measurer_stereo.cc
std::unique_ptr<StationMeasurer> MakePipelineMeasurer(const Config& config);

namespace {

// A stand-in that makes the daemon's plumbing testable without a vision pipeline: the area is
// the configured one, the boundary the shoreline, coverage the share of complete stations.
class FixedMeasurer : public StationMeasurer {
 public:
  IceMeasurement Measure(const std::vector<StationObservations>& stations,
                         const Config& config) override {
    IceMeasurement m;
    m.method = "fixed";
    m.coverage = StationCoverage(stations);
    if (m.coverage > 0) {
      m.area_m2 = config.measurement.fixed_area_m2;
      m.area_sigma_m2 = 0.0;
      m.ice_fraction = config.site.reservoir_area_m2 > 0
                           ? config.measurement.fixed_area_m2 / config.site.reservoir_area_m2
                           : 0.0;
      m.polygons.push_back({config.site.shoreline_enu});
    } else {
      m.note = "no station delivered frames from every camera";
    }
    for (const auto& st : stations) {
      for (const auto& c : st.captures) {
        if (!c.ok() || !c.frame) continue;
        CameraObservationStats s;
        s.camera_id = c.camera_id;
        s.station = st.station;
        s.segmentation = {{"width", c.frame->image.cols}, {"height", c.frame->image.rows}};
        s.overlay = c.frame->image;
        m.stats.push_back(s);
      }
    }
    return m;
  }
};

}  // namespace

double StationCoverage(const std::vector<StationObservations>& stations) {
  if (stations.empty()) return 0.0;
  int complete = 0;
  for (const auto& st : stations) {
    bool all = !st.captures.empty();
    for (const auto& c : st.captures) all = all && c.ok() && c.frame.has_value();
    complete += all ? 1 : 0;
  }
  return static_cast<double>(complete) / static_cast<double>(stations.size());
}

std::unique_ptr<StationMeasurer> MakeStationMeasurer(const Config& config) {
  if (config.measurement.method == "fixed") return std::make_unique<FixedMeasurer>();
  return MakePipelineMeasurer(config);
}

}  // namespace icewatch::daemon
