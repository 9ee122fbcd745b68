// The SQLite history: measurements, boundaries, observations, camera events, patrol runs.
// WAL journal, synchronous=FULL (see store.cc), busy timeout, foreign keys, versioned schema.
// Thread-safe: one connection behind a mutex (the write rate is a few rows per patrol).
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "daemon/time_util.h"
#include "drivers/ptz_driver.h"

struct sqlite3;

namespace icewatch::daemon {

struct MeasurementRecord {
  std::int64_t id = 0;
  Clock::time_point time;
  std::string patrol;
  std::int64_t patrol_run_id = 0;
  std::optional<double> area_m2;  // absent when nothing could be measured
  std::optional<double> area_sigma_m2;
  std::optional<double> ice_fraction;
  double reservoir_area_m2 = 0.0;
  double coverage = 0.0;  // share of the reservoir observed, 0..1
  std::string method;
  std::string quality;  // "ok", "partial", "failed"
  int stations_ok = 0;
  int stations_total = 0;
};

struct ObservationRecord {
  std::int64_t id = 0;
  std::int64_t measurement_id = 0;
  std::string camera_id;
  std::string station;
  std::string status;  // "ok" or why not ("camera_down", "no_frame", "move_timeout", ...)
  Clock::time_point time;
  std::optional<drivers::PtzPosition> reported;
  std::optional<drivers::PtzPosition> refined;
  std::string frame_file;
  std::string overlay_file;
  std::string segmentation_json = "{}";
};

struct CameraEventRecord {
  Clock::time_point time;
  std::string camera_id;
  std::string kind;  // "online", "offline", "reconnect", "error"
  std::string detail;
};

struct PatrolRunRecord {
  std::int64_t id = 0;
  std::string patrol;
  std::string trigger;  // "schedule", "api", "startup"
  Clock::time_point started;
  std::optional<Clock::time_point> finished;
  std::string status;  // "running", "ok", "partial", "failed", "aborted"
  int stations_ok = 0;
  int stations_failed = 0;
  std::optional<double> duration_s;
  std::string detail;
};

class StoreError : public std::runtime_error {
 public:
  StoreError(const std::string& message, bool disk_full)
      : std::runtime_error(message), disk_full_(disk_full) {}
  bool disk_full() const { return disk_full_; }

 private:
  bool disk_full_;
};

class Store {
 public:
  // Opens (creating if needed) and migrates to the current schema. Throws StoreError.
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  static int SchemaVersion();
  int user_version();

  std::int64_t BeginPatrolRun(const std::string& patrol, const std::string& trigger,
                              Clock::time_point started);
  void FinishPatrolRun(const PatrolRunRecord& run);
  // The measurement, its boundary and observations in one transaction; returns its id.
  std::int64_t InsertMeasurement(const MeasurementRecord& m, const std::string& boundary_geojson,
                                 const std::vector<ObservationRecord>& observations);
  void InsertCameraEvent(const CameraEventRecord& event);

  std::optional<MeasurementRecord> Latest();
  std::optional<MeasurementRecord> Measurement(std::int64_t id);
  // Newest first, time in [from, to].
  std::vector<MeasurementRecord> History(std::optional<Clock::time_point> from,
                                         std::optional<Clock::time_point> to, int limit);
  std::optional<std::string> Boundary(std::int64_t measurement_id);
  std::optional<ObservationRecord> Observation(std::int64_t id);
  std::vector<ObservationRecord> Observations(std::int64_t measurement_id);
  std::optional<PatrolRunRecord> LastRun(const std::string& patrol);
  std::vector<CameraEventRecord> CameraEvents(const std::string& camera_id, int limit);
  std::int64_t MeasurementCount();
  // Clears overlay_file for rows whose image retention removed.
  void ForgetOverlay(const std::string& overlay_file);

  std::string IntegrityCheck();  // "ok" when healthy
  bool Ping();
  // Caps the database size (pages): simulates a full disk in tests.
  void SetMaxPageCount(std::int64_t pages);
  const std::string& path() const { return path_; }

 private:
  void Exec(const char* sql);
  void Migrate();

  std::string path_;
  sqlite3* db_ = nullptr;
  std::mutex mutex_;
};

}  // namespace icewatch::daemon
