// The SQLite history: measurements, boundaries, observations, camera events, patrol runs.
// WAL journal, synchronous=FULL (see store.cc), busy timeout, foreign keys, versioned schema.
// Thread-safe: one connection behind a mutex (the write rate is a few rows per patrol).
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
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
  // area_m2 = observed_ice_m2 + estimated_ice_m2 (the unobserved part's estimate); absent for
  // rows before schema 3 and for methods that do not map.
  std::optional<double> observed_ice_m2;
  std::optional<double> unobserved_area_m2;
  std::optional<double> estimated_ice_m2;
  std::optional<double> estimated_ice_sigma_m2;
  std::string method;
  std::string quality;  // "ok", "partial", "failed"
  int stations_ok = 0;
  int stations_total = 0;
  // Served as open water under this declaration (schema 5; absent otherwise): the operator's
  // word, not a measurement. open_water_patrol: this patrol's number among the declaration's
  // patrols (1-based). Read back with the declaration's note, time and patrol count.
  std::optional<std::int64_t> open_water_declaration_id;
  int open_water_patrol = 0;
  std::string open_water_note;                           // read only
  std::optional<Clock::time_point> open_water_declared;  // read only
  int open_water_patrols = 0;                            // read only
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

// A station's reference keyframe for one camera (issue 20): the frame that station's later frames
// are registered to, and the pointing it was given (measure::BuildKeyframe). One per (station,
// camera); a new one replaces the old.
struct ReferenceRecord {
  std::string station;
  std::string camera_id;
  Clock::time_point time;               // when its frame was taken
  std::vector<unsigned char> image;     // the grey frame, PNG
  std::vector<unsigned char> land;      // its static-land mask (255 = registered on), PNG
  drivers::PtzPosition reported;        // the head's reported pose of the frame
  double azimuth_deg = 0.0, depression_deg = 0.0, roll_deg = 0.0;  // its pointing
  // The pointing the calibration alone gives the reported pose (measure's reported_pointing).
  std::optional<double> reported_azimuth_deg, reported_depression_deg, reported_roll_deg;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // pinhole intrinsics, pixels
  double absolute_depression_sigma_deg = 0.0;     // > 0: fitted to the shoreline / markers
  double quality = 0.0;     // the last registration's quality to it (0..1; 1 when built)
  int poor_patrols = 0;     // consecutive patrols whose registration quality was poor
  std::string calibration;  // the camera's calibration (JSON) it was built with
};

// A camera's roll learnt from the patrols' stereo anchors (daemon/roll_learner.h): a correction
// relative to the calibration's roll, kept while that roll is unchanged.
struct LearntRollRecord {
  std::string camera_id;
  double roll_correction_deg = 0.0;
  double variance_deg2 = 0.0;
  int patrols = 0;
  double calibration_roll_deg = 0.0;
  Clock::time_point time;  // last update
};

// A station's open-water appearance for one camera (issue 18, schema 4): the surface statistics
// the segmentation compares a one-class frame with (measure::AppearanceReference), recorded only
// from patrols run while the operator declared the reservoir open water. One per (station,
// camera); later declared patrols fold their frames into it.
struct AppearanceRecord {
  std::string station;
  std::string camera_id;
  std::string stats_json = "{}";  // measure::SurfaceStats as JSON (AppearanceStatsToJson)
  int frames = 0;                 // frames folded into it (>= 1 once stored)
  Clock::time_point recorded;     // the first frame folded in
  Clock::time_point updated;      // the last
  std::string patrol;             // the patrol of the last frame
  std::optional<std::int64_t> patrol_run_id;   // its run (patrol_runs.id), if known
  std::optional<std::int64_t> declaration_id;  // the declaration it was recorded under
  drivers::PtzPosition reported;               // the head's reported pose of the frames
};

// The operator's word that the reservoir is open water (POST /api/v1/references/open-water):
// the next `patrols` patrols (the running one included) before `expires` record each station's
// open-water appearance. Without one nothing is recorded.
struct OpenWaterDeclaration {
  std::int64_t id = 0;
  Clock::time_point declared;
  Clock::time_point expires;
  int patrols = 1;       // patrols to record, >= 1
  int patrols_done = 0;  // recorded so far
  std::string note;      // free text from the operator
  std::string closed;    // "" while active; "done", "superseded" or "reset"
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

  // Reference keyframes: one per (station, camera), replaced by a newer one.
  void PutReference(const ReferenceRecord& r);
  std::optional<ReferenceRecord> Reference(const std::string& station,
                                           const std::string& camera_id);
  // Every reference without its image and land blobs (listing).
  std::vector<ReferenceRecord> ReferenceList();
  void UpdateReferenceQuality(const std::string& station, const std::string& camera_id,
                              double quality, int poor_patrols);
  // Learnt rolls: one per camera.
  void PutLearntRoll(const LearntRollRecord& r);
  std::vector<LearntRollRecord> LearntRolls();
  // Forgets every reference keyframe and learnt roll (they are rebuilt by the next patrols).
  // Returns how many of each went.
  std::pair<int, int> DeleteLearnt();

  // The patrol run started last and still running (the patrol runner begins the run before the
  // measurement): its id and patrol name.
  std::optional<std::pair<std::int64_t, std::string>> RunningPatrolRun();

  // Open-water declarations and appearance references (schema 4). A new declaration closes the
  // active ones ("superseded"); returns its id.
  std::int64_t DeclareOpenWater(const OpenWaterDeclaration& d);
  // The newest declaration still open, with patrols left and not expired at `now`.
  std::optional<OpenWaterDeclaration> ActiveOpenWater(Clock::time_point now);
  // One declared patrol's references (each replaces its (station, camera) row) and the patrol
  // counted against declaration `declaration_id` (closed "done" when its patrols are done), in
  // one transaction. Writes nothing and returns false if that declaration is no longer active
  // at `now` (reset or expired meanwhile).
  bool PutOpenWaterPatrol(std::int64_t declaration_id, Clock::time_point now,
                          const std::vector<AppearanceRecord>& references);
  std::vector<AppearanceRecord> AppearanceList();
  // Forgets every appearance reference and closes the active declarations ("reset"). Returns
  // how many of each went.
  std::pair<int, int> DeleteAppearance();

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
