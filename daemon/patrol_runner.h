// Runs one patrol: both cameras station by station in step, frames -> measurement -> store.
// A failed station is recorded and the patrol goes on; the measurement's coverage says how much
// of the reservoir was seen.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <string>

#include "daemon/camera_worker.h"
#include "daemon/config.h"
#include "daemon/metrics.h"
#include "daemon/station_measurer.h"
#include "daemon/store.h"

namespace icewatch::daemon {

struct PatrolOutcome {
  std::int64_t run_id = 0;
  std::int64_t measurement_id = 0;  // 0 if none stored
  std::string status;               // "ok", "partial", "failed", "aborted"
  int stations_ok = 0;
  int stations_failed = 0;
  double duration_s = 0.0;
  std::string detail;
};

// A camera's stats at a station once measured, with the overlay file written for it.
struct MeasuredCapture {
  CameraObservationStats stats;  // overlay pixels released
  std::string overlay_file;
};

class PatrolRunner {
 public:
  PatrolRunner(Store* store, Metrics* metrics, StationMeasurer* measurer)
      : store_(store), metrics_(metrics), measurer_(measurer) {}

  // abort: set by SIGTERM; the current station's waits are cut short and the patrol stops.
  PatrolOutcome Run(const Config& config, const PatrolConfig& patrol,
                    const std::map<std::string, CameraWorker*>& workers, const std::string& trigger,
                    const std::atomic<bool>* abort);

 private:
  Store* store_;
  Metrics* metrics_;
  StationMeasurer* measurer_;
};

// The stored row of a patrol's measurement (stations_ok / stations_total left 0; quality "ok",
// or "failed" without an area; the runner lowers it to "partial"), and its boundary GeoJSON
// (RFC 7946, the figures and the open-water declaration, if any, in the properties).
MeasurementRecord MeasurementRecordOf(const IceMeasurement& m, const Config& config,
                                      const std::string& patrol, std::int64_t run_id,
                                      Clock::time_point time);
std::string MeasurementGeoJson(const IceMeasurement& m, const Config& config,
                               const std::string& patrol, Clock::time_point time);

// The patrol's stations: explicit, or generated from the shoreline.
std::vector<StationConfig> PatrolStations(const Config& config, const PatrolConfig& patrol);

}  // namespace icewatch::daemon
