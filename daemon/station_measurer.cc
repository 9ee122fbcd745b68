#include "daemon/station_measurer.h"

namespace icewatch::daemon {

// station_measurer_stereo.cc
std::unique_ptr<StationMeasurer> MakePipelineMeasurer(const Config& config, Store* store);

namespace {

// A stand-in that makes the daemon's plumbing testable without a vision pipeline: the area is
// the configured one, the boundary the shoreline, coverage the share of complete stations.
class FixedPatrol : public PatrolMeasurement {
 public:
  explicit FixedPatrol(const Config& config) : config_(config) {}

  std::vector<CameraObservationStats> AddStation(const StationObservations& station) override {
    StationObservations light;  // statuses only: Finish needs the coverage, not the pixels
    light.station = station.station;
    std::vector<CameraObservationStats> out;
    for (const auto& c : station.captures) {
      StationCapture lc = c;
      if (lc.frame) lc.frame->image = cv::Mat();
      light.captures.push_back(std::move(lc));
      if (!c.ok() || !c.frame) continue;
      CameraObservationStats s;
      s.camera_id = c.camera_id;
      s.station = station.station;
      s.segmentation = {{"width", c.frame->image.cols}, {"height", c.frame->image.rows}};
      s.overlay = c.frame->image;
      out.push_back(std::move(s));
    }
    stations_.push_back(std::move(light));
    return out;
  }

  IceMeasurement Finish() override {
    IceMeasurement m;
    m.method = "fixed";
    m.coverage = StationCoverage(stations_);
    if (m.coverage > 0) {
      m.area_m2 = config_.measurement.fixed_area_m2;
      m.area_sigma_m2 = 0.0;
      m.ice_fraction = config_.site.reservoir_area_m2 > 0
                           ? config_.measurement.fixed_area_m2 / config_.site.reservoir_area_m2
                           : 0.0;
      m.polygons.push_back({config_.site.shoreline_enu});
    } else {
      m.note = "no station delivered frames from every camera";
    }
    return m;
  }

 private:
  const Config& config_;
  std::vector<StationObservations> stations_;
};

class FixedMeasurer : public StationMeasurer {
 public:
  std::unique_ptr<PatrolMeasurement> Begin(const Config& config) override {
    return std::make_unique<FixedPatrol>(config);
  }
};

}  // namespace

IceMeasurement StationMeasurer::Measure(const std::vector<StationObservations>& stations,
                                        const Config& config) {
  std::unique_ptr<PatrolMeasurement> patrol = Begin(config);
  std::vector<CameraObservationStats> stats;
  for (const auto& st : stations) {
    for (auto& s : patrol->AddStation(st)) stats.push_back(std::move(s));
  }
  IceMeasurement m = patrol->Finish();
  m.stats = std::move(stats);
  return m;
}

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

std::unique_ptr<StationMeasurer> MakeStationMeasurer(const Config& config, Store* store) {
  if (config.measurement.method == "fixed") return std::make_unique<FixedMeasurer>();
  return MakePipelineMeasurer(config, store);
}

}  // namespace icewatch::daemon
