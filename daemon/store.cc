#include "daemon/store.h"

#include <sqlite3.h>

#include "daemon/store_migrations.h"

// Durability choice: synchronous=FULL. In WAL mode NORMAL survives a process crash but can lose
// the last transactions on power loss; an unattended edge box loses power in winter storms, and
// we write only a few rows per patrol, so the extra fsync per commit costs nothing that matters.

namespace icewatch::daemon {

namespace {

constexpr int kBusyTimeoutMs = 5000;

bool IsFull(int rc) { return (rc & 0xff) == SQLITE_FULL; }

[[noreturn]] void Fail(sqlite3* db, int rc, const std::string& what) {
  std::string msg = "database: " + what + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
  if (IsFull(rc)) msg += " (disk or database size limit full: reads keep working)";
  throw StoreError(msg, IsFull(rc));
}

// A prepared statement with typed binds and column reads; finalised on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    int rc = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr);
    if (rc != SQLITE_OK) Fail(db, rc, std::string("prepare ") + sql);
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& Bind(int i, const std::string& s) {
    sqlite3_bind_text(stmt_, i, s.c_str(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& Bind(int i, std::int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Stmt& Bind(int i, int v) { return Bind(i, static_cast<std::int64_t>(v)); }
  Stmt& Bind(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  Stmt& Bind(int i, const std::optional<double>& v) {
    if (v) return Bind(i, *v);
    sqlite3_bind_null(stmt_, i);
    return *this;
  }
  Stmt& Bind(int i, const std::optional<std::int64_t>& v) {
    if (v) return Bind(i, *v);
    sqlite3_bind_null(stmt_, i);
    return *this;
  }
  Stmt& Bind(int i, const std::vector<unsigned char>& blob) {
    sqlite3_bind_blob(stmt_, i, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
    return *this;
  }
  // True while rows come; throws on error.
  bool Step() {
    int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    Fail(db_, rc, std::string("step ") + sqlite3_sql(stmt_));
  }
  std::int64_t Int(int c) const { return sqlite3_column_int64(stmt_, c); }
  double Real(int c) const { return sqlite3_column_double(stmt_, c); }
  std::optional<double> OptReal(int c) const {
    if (sqlite3_column_type(stmt_, c) == SQLITE_NULL) return std::nullopt;
    return Real(c);
  }
  std::optional<std::int64_t> OptInt(int c) const {
    if (sqlite3_column_type(stmt_, c) == SQLITE_NULL) return std::nullopt;
    return Int(c);
  }
  std::string Text(int c) const {
    const unsigned char* t = sqlite3_column_text(stmt_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  bool Null(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }
  std::vector<unsigned char> Blob(int c) const {
    const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(stmt_, c));
    const int n = sqlite3_column_bytes(stmt_, c);
    return p ? std::vector<unsigned char>(p, p + n) : std::vector<unsigned char>();
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

constexpr const char* kMeasurementColumns =
    "id, time_ms, patrol, patrol_run_id, area_m2, area_sigma_m2, ice_fraction, reservoir_area_m2, "
    "coverage, method, quality, stations_ok, stations_total, observed_ice_m2, unobserved_area_m2, "
    "estimated_ice_m2, estimated_ice_sigma_m2, open_water_declaration_id, open_water_patrol, "
    "(SELECT note FROM open_water_declarations d WHERE d.id = "
    "measurements.open_water_declaration_id), "
    "(SELECT declared_ms FROM open_water_declarations d WHERE d.id = "
    "measurements.open_water_declaration_id), "
    "(SELECT patrols FROM open_water_declarations d WHERE d.id = "
    "measurements.open_water_declaration_id)";

MeasurementRecord ReadMeasurement(const Stmt& s) {
  MeasurementRecord m;
  m.id = s.Int(0);
  m.time = FromUnixMs(s.Int(1));
  m.patrol = s.Text(2);
  m.patrol_run_id = s.Int(3);
  m.area_m2 = s.OptReal(4);
  m.area_sigma_m2 = s.OptReal(5);
  m.ice_fraction = s.OptReal(6);
  m.reservoir_area_m2 = s.Real(7);
  m.coverage = s.Real(8);
  m.method = s.Text(9);
  m.quality = s.Text(10);
  m.stations_ok = static_cast<int>(s.Int(11));
  m.stations_total = static_cast<int>(s.Int(12));
  m.observed_ice_m2 = s.OptReal(13);
  m.unobserved_area_m2 = s.OptReal(14);
  m.estimated_ice_m2 = s.OptReal(15);
  m.estimated_ice_sigma_m2 = s.OptReal(16);
  m.open_water_declaration_id = s.OptInt(17);
  m.open_water_patrol = static_cast<int>(s.OptInt(18).value_or(0));
  m.open_water_note = s.Text(19);
  if (auto ms = s.OptInt(20)) m.open_water_declared = FromUnixMs(*ms);
  m.open_water_patrols = static_cast<int>(s.OptInt(21).value_or(0));
  return m;
}

std::optional<drivers::PtzPosition> ReadPose(const Stmt& s, int c) {
  if (s.Null(c)) return std::nullopt;
  return drivers::PtzPosition{s.Real(c), s.Real(c + 1), s.Real(c + 2)};
}

void BindPose(Stmt& s, int i, const std::optional<drivers::PtzPosition>& p) {
  s.Bind(i, p ? std::optional<double>(p->pan_deg) : std::nullopt);
  s.Bind(i + 1, p ? std::optional<double>(p->tilt_deg) : std::nullopt);
  s.Bind(i + 2, p ? std::optional<double>(p->zoom) : std::nullopt);
}

}  // namespace

Store::Store(const std::string& path) : path_(path) {
  int rc = sqlite3_open_v2(path.c_str(), &db_,
                           SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                           nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = "database " + path + ": cannot open: " +
                      (db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc));
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError(msg, false);
  }
  sqlite3_busy_timeout(db_, kBusyTimeoutMs);
  sqlite3_extended_result_codes(db_, 1);
  Exec("PRAGMA journal_mode=WAL");
  Exec("PRAGMA synchronous=FULL");
  Exec("PRAGMA foreign_keys=ON");
  Migrate();
}

Store::~Store() {
  if (db_ != nullptr) {
    // Fold the WAL back so the file is self-contained after a clean stop.
    sqlite3_exec(db_, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
  }
}

int Store::SchemaVersion() { return static_cast<int>(StoreMigrations().size()); }

void Store::Exec(const char* sql) {
  char* err = nullptr;
  int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = "database " + path_ + ": " + (err ? err : sqlite3_errstr(rc));
    sqlite3_free(err);
    throw StoreError(msg, IsFull(rc));
  }
}

int Store::user_version() {
  std::lock_guard lock(mutex_);
  Stmt s(db_, "PRAGMA user_version");
  return s.Step() ? static_cast<int>(s.Int(0)) : 0;
}

void Store::Migrate() {
  int version = 0;
  {
    Stmt s(db_, "PRAGMA user_version");
    if (s.Step()) version = static_cast<int>(s.Int(0));
  }
  const auto& migrations = StoreMigrations();
  if (version > static_cast<int>(migrations.size())) {
    throw StoreError("database " + path_ + ": schema version " + std::to_string(version) +
                         " is newer than this icewatchd (" + std::to_string(migrations.size()) +
                         "): refusing to touch it",
                     false);
  }
  for (int v = version; v < static_cast<int>(migrations.size()); ++v) {
    // Each step and its version bump commit together: a crash mid-migration rolls back.
    Exec("BEGIN IMMEDIATE");
    try {
      Exec(migrations[v]);
      Exec(("PRAGMA user_version=" + std::to_string(v + 1)).c_str());
      Exec("COMMIT");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }
}

std::int64_t Store::BeginPatrolRun(const std::string& patrol, const std::string& trigger,
                                   Clock::time_point started) {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "INSERT INTO patrol_runs(patrol, trigger, started, started_ms, status) "
         "VALUES(?, ?, ?, ?, 'running')");
  s.Bind(1, patrol).Bind(2, trigger).Bind(3, FormatIso(started)).Bind(4, ToUnixMs(started));
  s.Step();
  return sqlite3_last_insert_rowid(db_);
}

void Store::FinishPatrolRun(const PatrolRunRecord& run) {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "UPDATE patrol_runs SET finished=?, status=?, stations_ok=?, stations_failed=?, "
         "duration_s=?, detail=? WHERE id=?");
  s.Bind(1, run.finished ? FormatIso(*run.finished) : std::string())
      .Bind(2, run.status)
      .Bind(3, run.stations_ok)
      .Bind(4, run.stations_failed)
      .Bind(5, run.duration_s)
      .Bind(6, run.detail)
      .Bind(7, run.id);
  s.Step();
}

std::int64_t Store::InsertMeasurement(const MeasurementRecord& m,
                                      const std::string& boundary_geojson,
                                      const std::vector<ObservationRecord>& observations) {
  std::lock_guard lock(mutex_);
  Exec("BEGIN IMMEDIATE");
  try {
    Stmt s(db_,
           "INSERT INTO measurements(time, time_ms, patrol, patrol_run_id, area_m2, area_sigma_m2, "
           "ice_fraction, reservoir_area_m2, coverage, method, quality, stations_ok, "
           "stations_total, observed_ice_m2, unobserved_area_m2, estimated_ice_m2, "
           "estimated_ice_sigma_m2, open_water_declaration_id, open_water_patrol) "
           "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    s.Bind(1, FormatIso(m.time)).Bind(2, ToUnixMs(m.time)).Bind(3, m.patrol);
    if (m.patrol_run_id > 0) s.Bind(4, m.patrol_run_id);
    s.Bind(5, m.area_m2).Bind(6, m.area_sigma_m2).Bind(7, m.ice_fraction);
    s.Bind(8, m.reservoir_area_m2).Bind(9, m.coverage).Bind(10, m.method).Bind(11, m.quality);
    s.Bind(12, m.stations_ok).Bind(13, m.stations_total);
    s.Bind(14, m.observed_ice_m2).Bind(15, m.unobserved_area_m2).Bind(16, m.estimated_ice_m2);
    s.Bind(17, m.estimated_ice_sigma_m2).Bind(18, m.open_water_declaration_id);
    if (m.open_water_declaration_id) s.Bind(19, m.open_water_patrol);
    s.Step();
    std::int64_t id = sqlite3_last_insert_rowid(db_);
    Stmt b(db_, "INSERT INTO boundaries(measurement_id, geojson) VALUES(?, ?)");
    b.Bind(1, id).Bind(2, boundary_geojson);
    b.Step();
    for (const auto& o : observations) {
      Stmt os(db_,
              "INSERT INTO observations(measurement_id, camera_id, station, status, time, "
              "reported_pan_deg, reported_tilt_deg, reported_zoom, refined_pan_deg, "
              "refined_tilt_deg, refined_zoom, frame_file, overlay_file, segmentation_json) "
              "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
      os.Bind(1, id).Bind(2, o.camera_id).Bind(3, o.station).Bind(4, o.status);
      os.Bind(5, FormatIso(o.time));
      BindPose(os, 6, o.reported);
      BindPose(os, 9, o.refined);
      os.Bind(12, o.frame_file).Bind(13, o.overlay_file).Bind(14, o.segmentation_json);
      os.Step();
    }
    Exec("COMMIT");
    return id;
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

void Store::InsertCameraEvent(const CameraEventRecord& e) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, "INSERT INTO camera_events(time, time_ms, camera_id, kind, detail) VALUES(?,?,?,?,?)");
  s.Bind(1, FormatIso(e.time)).Bind(2, ToUnixMs(e.time)).Bind(3, e.camera_id).Bind(4, e.kind);
  s.Bind(5, e.detail);
  s.Step();
}

std::optional<MeasurementRecord> Store::Latest() {
  std::lock_guard lock(mutex_);
  Stmt s(db_, (std::string("SELECT ") + kMeasurementColumns +
               " FROM measurements ORDER BY time_ms DESC, id DESC LIMIT 1")
                  .c_str());
  if (!s.Step()) return std::nullopt;
  return ReadMeasurement(s);
}

std::optional<MeasurementRecord> Store::Measurement(std::int64_t id) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, (std::string("SELECT ") + kMeasurementColumns + " FROM measurements WHERE id=?")
                  .c_str());
  s.Bind(1, id);
  if (!s.Step()) return std::nullopt;
  return ReadMeasurement(s);
}

std::vector<MeasurementRecord> Store::History(std::optional<Clock::time_point> from,
                                              std::optional<Clock::time_point> to, int limit) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, (std::string("SELECT ") + kMeasurementColumns +
               " FROM measurements WHERE time_ms >= ? AND time_ms <= ? "
               "ORDER BY time_ms DESC, id DESC LIMIT ?")
                  .c_str());
  s.Bind(1, from ? ToUnixMs(*from) : INT64_MIN).Bind(2, to ? ToUnixMs(*to) : INT64_MAX);
  s.Bind(3, limit);
  std::vector<MeasurementRecord> out;
  while (s.Step()) out.push_back(ReadMeasurement(s));
  return out;
}

std::optional<std::string> Store::Boundary(std::int64_t measurement_id) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, "SELECT geojson FROM boundaries WHERE measurement_id=?");
  s.Bind(1, measurement_id);
  if (!s.Step()) return std::nullopt;
  return s.Text(0);
}

namespace {
constexpr const char* kObservationSelect =
    "SELECT id, measurement_id, camera_id, station, status, time, reported_pan_deg, "
    "reported_tilt_deg, reported_zoom, refined_pan_deg, refined_tilt_deg, refined_zoom, "
    "frame_file, overlay_file, segmentation_json FROM observations ";
ObservationRecord ReadObservation(const Stmt& s) {
  ObservationRecord o;
  o.id = s.Int(0);
  o.measurement_id = s.Int(1);
  o.camera_id = s.Text(2);
  o.station = s.Text(3);
  o.status = s.Text(4);
  o.time = ParseIso(s.Text(5)).value_or(Clock::time_point{});
  o.reported = ReadPose(s, 6);
  o.refined = ReadPose(s, 9);
  o.frame_file = s.Text(12);
  o.overlay_file = s.Text(13);
  o.segmentation_json = s.Text(14);
  return o;
}
}  // namespace

std::optional<ObservationRecord> Store::Observation(std::int64_t id) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, (std::string(kObservationSelect) + "WHERE id=?").c_str());
  s.Bind(1, id);
  if (!s.Step()) return std::nullopt;
  return ReadObservation(s);
}

std::vector<ObservationRecord> Store::Observations(std::int64_t measurement_id) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, (std::string(kObservationSelect) + "WHERE measurement_id=? ORDER BY id").c_str());
  s.Bind(1, measurement_id);
  std::vector<ObservationRecord> out;
  while (s.Step()) out.push_back(ReadObservation(s));
  return out;
}

std::optional<PatrolRunRecord> Store::LastRun(const std::string& patrol) {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "SELECT id, patrol, trigger, started_ms, finished, status, stations_ok, stations_failed, "
         "duration_s, detail FROM patrol_runs WHERE patrol=? ORDER BY started_ms DESC, id DESC "
         "LIMIT 1");
  s.Bind(1, patrol);
  if (!s.Step()) return std::nullopt;
  PatrolRunRecord r;
  r.id = s.Int(0);
  r.patrol = s.Text(1);
  r.trigger = s.Text(2);
  r.started = FromUnixMs(s.Int(3));
  if (!s.Null(4)) r.finished = ParseIso(s.Text(4));
  r.status = s.Text(5);
  r.stations_ok = static_cast<int>(s.Int(6));
  r.stations_failed = static_cast<int>(s.Int(7));
  r.duration_s = s.OptReal(8);
  r.detail = s.Text(9);
  return r;
}

std::vector<CameraEventRecord> Store::CameraEvents(const std::string& camera_id, int limit) {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "SELECT time_ms, camera_id, kind, detail FROM camera_events WHERE camera_id=? "
         "ORDER BY time_ms DESC, id DESC LIMIT ?");
  s.Bind(1, camera_id).Bind(2, limit);
  std::vector<CameraEventRecord> out;
  while (s.Step()) out.push_back({FromUnixMs(s.Int(0)), s.Text(1), s.Text(2), s.Text(3)});
  return out;
}

std::int64_t Store::MeasurementCount() {
  std::lock_guard lock(mutex_);
  Stmt s(db_, "SELECT count(*) FROM measurements");
  return s.Step() ? s.Int(0) : 0;
}

void Store::ForgetOverlay(const std::string& overlay_file) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, "UPDATE observations SET overlay_file='' WHERE overlay_file=?");
  s.Bind(1, overlay_file);
  s.Step();
}

namespace {
// Columns 0..19 of reference_keyframes after "station, camera_id, time_ms"; the blobs last.
constexpr const char* kReferenceColumns =
    "station, camera_id, time_ms, reported_pan_deg, reported_tilt_deg, reported_zoom, "
    "azimuth_deg, depression_deg, roll_deg, reported_azimuth_deg, reported_depression_deg, "
    "reported_roll_deg, fx, fy, cx, cy, absolute_depression_sigma_deg, quality, poor_patrols, "
    "calibration";
ReferenceRecord ReadReference(const Stmt& s, bool blobs) {
  ReferenceRecord r;
  r.station = s.Text(0);
  r.camera_id = s.Text(1);
  r.time = FromUnixMs(s.Int(2));
  r.reported = {s.Real(3), s.Real(4), s.Real(5)};
  r.azimuth_deg = s.Real(6);
  r.depression_deg = s.Real(7);
  r.roll_deg = s.Real(8);
  r.reported_azimuth_deg = s.OptReal(9);
  r.reported_depression_deg = s.OptReal(10);
  r.reported_roll_deg = s.OptReal(11);
  r.fx = s.Real(12);
  r.fy = s.Real(13);
  r.cx = s.Real(14);
  r.cy = s.Real(15);
  r.absolute_depression_sigma_deg = s.Real(16);
  r.quality = s.Real(17);
  r.poor_patrols = static_cast<int>(s.Int(18));
  r.calibration = s.Text(19);
  if (blobs) {
    r.image = s.Blob(20);
    r.land = s.Blob(21);
  }
  return r;
}
}  // namespace

void Store::PutReference(const ReferenceRecord& r) {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "INSERT OR REPLACE INTO reference_keyframes(station, camera_id, time, time_ms, image_png, "
         "land_png, reported_pan_deg, reported_tilt_deg, reported_zoom, azimuth_deg, "
         "depression_deg, roll_deg, reported_azimuth_deg, reported_depression_deg, "
         "reported_roll_deg, fx, fy, cx, cy, absolute_depression_sigma_deg, quality, "
         "poor_patrols, calibration) "
         "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  s.Bind(1, r.station).Bind(2, r.camera_id).Bind(3, FormatIso(r.time)).Bind(4, ToUnixMs(r.time));
  s.Bind(5, r.image).Bind(6, r.land);
  s.Bind(7, r.reported.pan_deg).Bind(8, r.reported.tilt_deg).Bind(9, r.reported.zoom);
  s.Bind(10, r.azimuth_deg).Bind(11, r.depression_deg).Bind(12, r.roll_deg);
  s.Bind(13, r.reported_azimuth_deg).Bind(14, r.reported_depression_deg);
  s.Bind(15, r.reported_roll_deg);
  s.Bind(16, r.fx).Bind(17, r.fy).Bind(18, r.cx).Bind(19, r.cy);
  s.Bind(20, r.absolute_depression_sigma_deg).Bind(21, r.quality).Bind(22, r.poor_patrols);
  s.Bind(23, r.calibration);
  s.Step();
}

std::optional<ReferenceRecord> Store::Reference(const std::string& station,
                                                const std::string& camera_id) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, (std::string("SELECT ") + kReferenceColumns +
               ", image_png, land_png FROM reference_keyframes WHERE station=? AND camera_id=?")
                  .c_str());
  s.Bind(1, station).Bind(2, camera_id);
  if (!s.Step()) return std::nullopt;
  return ReadReference(s, true);
}

std::vector<ReferenceRecord> Store::ReferenceList() {
  std::lock_guard lock(mutex_);
  Stmt s(db_, (std::string("SELECT ") + kReferenceColumns +
               " FROM reference_keyframes ORDER BY station, camera_id")
                  .c_str());
  std::vector<ReferenceRecord> out;
  while (s.Step()) out.push_back(ReadReference(s, false));
  return out;
}

void Store::UpdateReferenceQuality(const std::string& station, const std::string& camera_id,
                                   double quality, int poor_patrols) {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "UPDATE reference_keyframes SET quality=?, poor_patrols=? WHERE station=? AND "
         "camera_id=?");
  s.Bind(1, quality).Bind(2, poor_patrols).Bind(3, station).Bind(4, camera_id);
  s.Step();
}

void Store::PutLearntRoll(const LearntRollRecord& r) {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "INSERT OR REPLACE INTO learnt_rolls(camera_id, roll_correction_deg, variance_deg2, "
         "patrols, calibration_roll_deg, time) VALUES(?, ?, ?, ?, ?, ?)");
  s.Bind(1, r.camera_id).Bind(2, r.roll_correction_deg).Bind(3, r.variance_deg2);
  s.Bind(4, r.patrols).Bind(5, r.calibration_roll_deg).Bind(6, FormatIso(r.time));
  s.Step();
}

std::vector<LearntRollRecord> Store::LearntRolls() {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "SELECT camera_id, roll_correction_deg, variance_deg2, patrols, calibration_roll_deg, "
         "time FROM learnt_rolls ORDER BY camera_id");
  std::vector<LearntRollRecord> out;
  while (s.Step()) {
    LearntRollRecord r;
    r.camera_id = s.Text(0);
    r.roll_correction_deg = s.Real(1);
    r.variance_deg2 = s.Real(2);
    r.patrols = static_cast<int>(s.Int(3));
    r.calibration_roll_deg = s.Real(4);
    r.time = ParseIso(s.Text(5)).value_or(Clock::time_point{});
    out.push_back(r);
  }
  return out;
}

std::pair<int, int> Store::DeleteLearnt() {
  std::lock_guard lock(mutex_);
  Exec("BEGIN IMMEDIATE");
  try {
    Exec("DELETE FROM reference_keyframes");
    const int refs = sqlite3_changes(db_);
    Exec("DELETE FROM learnt_rolls");
    const int rolls = sqlite3_changes(db_);
    Exec("COMMIT");
    return {refs, rolls};
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

std::optional<std::pair<std::int64_t, std::string>> Store::RunningPatrolRun() {
  std::lock_guard lock(mutex_);
  Stmt s(db_, "SELECT id, patrol FROM patrol_runs WHERE status='running' ORDER BY id DESC LIMIT 1");
  if (!s.Step()) return std::nullopt;
  return std::make_pair(s.Int(0), s.Text(1));
}

namespace {
constexpr const char* kDeclarationSelect =
    "SELECT id, declared_ms, expires_ms, patrols, patrols_done, note, closed FROM "
    "open_water_declarations ";
OpenWaterDeclaration ReadDeclaration(const Stmt& s) {
  OpenWaterDeclaration d;
  d.id = s.Int(0);
  d.declared = FromUnixMs(s.Int(1));
  d.expires = FromUnixMs(s.Int(2));
  d.patrols = static_cast<int>(s.Int(3));
  d.patrols_done = static_cast<int>(s.Int(4));
  d.note = s.Text(5);
  d.closed = s.Text(6);
  return d;
}
}  // namespace

std::int64_t Store::DeclareOpenWater(const OpenWaterDeclaration& d) {
  std::lock_guard lock(mutex_);
  Exec("BEGIN IMMEDIATE");
  try {
    Exec("UPDATE open_water_declarations SET closed='superseded' WHERE closed IS NULL");
    Stmt s(db_,
           "INSERT INTO open_water_declarations(declared, declared_ms, expires_ms, patrols, "
           "patrols_done, note) VALUES(?, ?, ?, ?, 0, ?)");
    s.Bind(1, FormatIso(d.declared)).Bind(2, ToUnixMs(d.declared)).Bind(3, ToUnixMs(d.expires));
    s.Bind(4, d.patrols).Bind(5, d.note);
    s.Step();
    const std::int64_t id = sqlite3_last_insert_rowid(db_);
    Exec("COMMIT");
    return id;
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

std::optional<OpenWaterDeclaration> Store::ActiveOpenWater(Clock::time_point now) {
  std::lock_guard lock(mutex_);
  Stmt s(db_, (std::string(kDeclarationSelect) +
               "WHERE closed IS NULL AND patrols_done < patrols AND expires_ms > ? "
               "ORDER BY id DESC LIMIT 1")
                  .c_str());
  s.Bind(1, ToUnixMs(now));
  if (!s.Step()) return std::nullopt;
  return ReadDeclaration(s);
}

bool Store::PutOpenWaterPatrol(std::int64_t declaration_id, Clock::time_point now,
                               const std::vector<AppearanceRecord>& references) {
  std::lock_guard lock(mutex_);
  Exec("BEGIN IMMEDIATE");
  try {
    {
      Stmt d(db_, (std::string(kDeclarationSelect) +
                   "WHERE id=? AND closed IS NULL AND patrols_done < patrols AND expires_ms > ?")
                      .c_str());
      d.Bind(1, declaration_id).Bind(2, ToUnixMs(now));
      if (!d.Step()) {
        Exec("ROLLBACK");
        return false;
      }
    }
    for (const AppearanceRecord& r : references) {
      Stmt s(db_,
             "INSERT OR REPLACE INTO appearance_references(station, camera_id, stats_json, frames, "
             "recorded, recorded_ms, updated, updated_ms, patrol, patrol_run_id, declaration_id, "
             "reported_pan_deg, reported_tilt_deg, reported_zoom) "
             "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
      s.Bind(1, r.station).Bind(2, r.camera_id).Bind(3, r.stats_json).Bind(4, r.frames);
      s.Bind(5, FormatIso(r.recorded)).Bind(6, ToUnixMs(r.recorded));
      s.Bind(7, FormatIso(r.updated)).Bind(8, ToUnixMs(r.updated));
      s.Bind(9, r.patrol).Bind(10, r.patrol_run_id).Bind(11, r.declaration_id);
      s.Bind(12, r.reported.pan_deg).Bind(13, r.reported.tilt_deg).Bind(14, r.reported.zoom);
      s.Step();
    }
    Stmt u(db_,
           "UPDATE open_water_declarations SET patrols_done = patrols_done + 1, "
           "closed = CASE WHEN patrols_done + 1 >= patrols THEN 'done' ELSE NULL END WHERE id=?");
    u.Bind(1, declaration_id);
    u.Step();
    Exec("COMMIT");
    return true;
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

std::vector<AppearanceRecord> Store::AppearanceList() {
  std::lock_guard lock(mutex_);
  Stmt s(db_,
         "SELECT station, camera_id, stats_json, frames, recorded_ms, updated_ms, patrol, "
         "patrol_run_id, declaration_id, reported_pan_deg, reported_tilt_deg, reported_zoom FROM "
         "appearance_references ORDER BY station, camera_id");
  std::vector<AppearanceRecord> out;
  while (s.Step()) {
    AppearanceRecord r;
    r.station = s.Text(0);
    r.camera_id = s.Text(1);
    r.stats_json = s.Text(2);
    r.frames = static_cast<int>(s.Int(3));
    r.recorded = FromUnixMs(s.Int(4));
    r.updated = FromUnixMs(s.Int(5));
    r.patrol = s.Text(6);
    r.patrol_run_id = s.OptInt(7);
    r.declaration_id = s.OptInt(8);
    r.reported = {s.Real(9), s.Real(10), s.Real(11)};
    out.push_back(std::move(r));
  }
  return out;
}

std::pair<int, int> Store::DeleteAppearance() {
  std::lock_guard lock(mutex_);
  Exec("BEGIN IMMEDIATE");
  try {
    Exec("DELETE FROM appearance_references");
    const int refs = sqlite3_changes(db_);
    Exec("UPDATE open_water_declarations SET closed='reset' WHERE closed IS NULL");
    const int declarations = sqlite3_changes(db_);
    Exec("COMMIT");
    return {refs, declarations};
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

std::string Store::IntegrityCheck() {
  std::lock_guard lock(mutex_);
  Stmt s(db_, "PRAGMA integrity_check");
  std::string out;
  while (s.Step()) out += (out.empty() ? "" : "; ") + s.Text(0);
  return out;
}

bool Store::Ping() {
  try {
    std::lock_guard lock(mutex_);
    Stmt s(db_, "SELECT 1");
    return s.Step();
  } catch (const StoreError&) {
    return false;
  }
}

void Store::SetMaxPageCount(std::int64_t pages) {
  std::lock_guard lock(mutex_);
  Exec(("PRAGMA max_page_count=" + std::to_string(pages)).c_str());
}

}  // namespace icewatch::daemon
