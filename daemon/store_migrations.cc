#include "daemon/store_migrations.h"

namespace icewatch::daemon {

const std::vector<const char*>& StoreMigrations() {
  static const std::vector<const char*> migrations = {
      // 1: the initial schema. Times are ISO 8601 UTC text plus unix milliseconds for ranges.
      R"sql(
CREATE TABLE patrol_runs (
  id INTEGER PRIMARY KEY,
  patrol TEXT NOT NULL,
  trigger TEXT NOT NULL,
  started TEXT NOT NULL,
  started_ms INTEGER NOT NULL,
  finished TEXT,
  status TEXT NOT NULL,
  stations_ok INTEGER NOT NULL DEFAULT 0,
  stations_failed INTEGER NOT NULL DEFAULT 0,
  duration_s REAL,
  detail TEXT NOT NULL DEFAULT ''
);
CREATE INDEX patrol_runs_by_patrol ON patrol_runs(patrol, started_ms);
CREATE TABLE measurements (
  id INTEGER PRIMARY KEY,
  time TEXT NOT NULL,
  time_ms INTEGER NOT NULL,
  patrol TEXT NOT NULL,
  patrol_run_id INTEGER REFERENCES patrol_runs(id) ON DELETE SET NULL,
  area_m2 REAL,
  area_sigma_m2 REAL,
  ice_fraction REAL,
  reservoir_area_m2 REAL NOT NULL,
  coverage REAL NOT NULL,
  method TEXT NOT NULL,
  quality TEXT NOT NULL,
  stations_ok INTEGER NOT NULL,
  stations_total INTEGER NOT NULL
);
CREATE INDEX measurements_by_time ON measurements(time_ms);
CREATE TABLE boundaries (
  measurement_id INTEGER PRIMARY KEY REFERENCES measurements(id) ON DELETE CASCADE,
  geojson TEXT NOT NULL
);
CREATE TABLE observations (
  id INTEGER PRIMARY KEY,
  measurement_id INTEGER NOT NULL REFERENCES measurements(id) ON DELETE CASCADE,
  camera_id TEXT NOT NULL,
  station TEXT NOT NULL,
  status TEXT NOT NULL,
  time TEXT NOT NULL,
  reported_pan_deg REAL, reported_tilt_deg REAL, reported_zoom REAL,
  refined_pan_deg REAL, refined_tilt_deg REAL, refined_zoom REAL,
  frame_file TEXT NOT NULL DEFAULT '',
  overlay_file TEXT NOT NULL DEFAULT '',
  segmentation_json TEXT NOT NULL DEFAULT '{}'
);
CREATE INDEX observations_by_measurement ON observations(measurement_id);
CREATE TABLE camera_events (
  id INTEGER PRIMARY KEY,
  time TEXT NOT NULL,
  time_ms INTEGER NOT NULL,
  camera_id TEXT NOT NULL,
  kind TEXT NOT NULL,
  detail TEXT NOT NULL DEFAULT ''
);
CREATE INDEX camera_events_by_camera ON camera_events(camera_id, time_ms);
)sql",
      // 2: what the pipeline learns and keeps across restarts (issue 20): the reference keyframe
      // of each station and camera (grey frame and land mask as PNG) and each camera's learnt
      // roll.
      R"sql(
CREATE TABLE reference_keyframes (
  station TEXT NOT NULL,
  camera_id TEXT NOT NULL,
  time TEXT NOT NULL,
  time_ms INTEGER NOT NULL,
  image_png BLOB NOT NULL,
  land_png BLOB NOT NULL,
  reported_pan_deg REAL NOT NULL, reported_tilt_deg REAL NOT NULL, reported_zoom REAL NOT NULL,
  azimuth_deg REAL NOT NULL, depression_deg REAL NOT NULL, roll_deg REAL NOT NULL,
  reported_azimuth_deg REAL, reported_depression_deg REAL, reported_roll_deg REAL,
  fx REAL NOT NULL, fy REAL NOT NULL, cx REAL NOT NULL, cy REAL NOT NULL,
  absolute_depression_sigma_deg REAL NOT NULL,
  quality REAL NOT NULL,
  poor_patrols INTEGER NOT NULL DEFAULT 0,
  calibration TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (station, camera_id)
);
CREATE TABLE learnt_rolls (
  camera_id TEXT PRIMARY KEY,
  roll_correction_deg REAL NOT NULL,
  variance_deg2 REAL NOT NULL,
  patrols INTEGER NOT NULL,
  calibration_roll_deg REAL NOT NULL,
  time TEXT NOT NULL
);
)sql",
      // 3: the served area covers the whole reservoir (issue 20): how much of it was seen and
      // how much estimated.
      R"sql(
ALTER TABLE measurements ADD COLUMN observed_ice_m2 REAL;
ALTER TABLE measurements ADD COLUMN unobserved_area_m2 REAL;
ALTER TABLE measurements ADD COLUMN estimated_ice_m2 REAL;
ALTER TABLE measurements ADD COLUMN estimated_ice_sigma_m2 REAL;
)sql",
      // 4: site memory (issue 18): each station's open-water appearance per camera, recorded only
      // while the operator has declared the reservoir open water (open_water_declarations), with
      // the reported pose it was seen at and the patrol run it came from. stats_json is the
      // measure::SurfaceStats of the surface (daemon/reference_keyframes.h serialises it);
      // frames counts the frames folded into it. A declaration counts the patrols it asked for
      // and those done; closed is NULL while it is active, else 'done', 'superseded' or 'reset'.
      R"sql(
CREATE TABLE open_water_declarations (
  id INTEGER PRIMARY KEY,
  declared TEXT NOT NULL,
  declared_ms INTEGER NOT NULL,
  expires_ms INTEGER NOT NULL,
  patrols INTEGER NOT NULL,
  patrols_done INTEGER NOT NULL DEFAULT 0,
  note TEXT NOT NULL DEFAULT '',
  closed TEXT
);
CREATE TABLE appearance_references (
  station TEXT NOT NULL,
  camera_id TEXT NOT NULL,
  stats_json TEXT NOT NULL,
  frames INTEGER NOT NULL,
  recorded TEXT NOT NULL,
  recorded_ms INTEGER NOT NULL,
  updated TEXT NOT NULL,
  updated_ms INTEGER NOT NULL,
  patrol TEXT NOT NULL DEFAULT '',
  patrol_run_id INTEGER REFERENCES patrol_runs(id) ON DELETE SET NULL,
  declaration_id INTEGER REFERENCES open_water_declarations(id) ON DELETE SET NULL,
  reported_pan_deg REAL NOT NULL, reported_tilt_deg REAL NOT NULL, reported_zoom REAL NOT NULL,
  PRIMARY KEY (station, camera_id)
);
)sql",
      // 5: a patrol run under an open-water declaration is served as open water (issue 20): the
      // declaration it was served under and its number among the declaration's patrols (1-based).
      R"sql(
ALTER TABLE measurements ADD COLUMN open_water_declaration_id INTEGER
  REFERENCES open_water_declarations(id) ON DELETE SET NULL;
ALTER TABLE measurements ADD COLUMN open_water_patrol INTEGER;
)sql",
  };
  return migrations;
}

}  // namespace icewatch::daemon
