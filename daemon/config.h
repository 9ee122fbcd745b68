// icewatchd's configuration (JSON). config/icewatch.example.json + config/README.md document
// every key. LoadConfig collects every problem and throws ConfigError listing them all.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "daemon/config_check.h"
#include "drivers/ptz_driver.h"

namespace icewatch::daemon {

struct GcpConfig {
  std::string id;
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();
};

struct SiteConfig {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double h_m = 0.0;
  // The water/ice surface: a fixed level, or re-read from a file before each patrol (a gauge
  // exporter writes {"surface_up_m": x}); the fixed value is the fallback.
  double surface_up_m = 0.0;
  std::string surface_source = "fixed";  // "fixed" | "file"
  std::string surface_file;
  std::vector<Eigen::Vector2d> shoreline_enu;  // CCW ring, not closed
  double reservoir_area_m2 = 0.0;              // from the shoreline unless given
  std::vector<GcpConfig> gcps;
  std::string calibration_file;
};

struct LensConfig {
  int width_px = 1920;
  int height_px = 1080;
  double pixel_um = 2.9;
  std::vector<std::pair<double, double>> zoom_curve_mm;      // [[zoom 0..1, focal mm], ...]
  std::vector<std::pair<double, double>> k1 = {{0.0, 0.0}};  // radial distortion by zoom
  std::vector<std::pair<double, double>> k2 = {{0.0, 0.0}};
};

// How the camera's reported pan/tilt map to the world (DESIGN.md section 2).
struct MappingConfig {
  double pan_zero_azimuth_deg = 0.0;
  double tilt_offset_deg = 0.0;
};

struct TimeoutsConfig {
  double connect_s = 5.0;
  double request_s = 5.0;
  double move_s = 30.0;
  double frame_s = 5.0;
  double steady_s = 0.5;  // position unchanged this long after idle = steady
  // Identical frames this long = frozen stream (reconnect); 0 = off (a still scene may repeat).
  double frozen_s = 10.0;
  double backoff_max_s = 60.0;
};

struct CameraConfig {
  std::string id;
  std::string driver;  // "onvif", "hikvision", "dahua", "sim", "fake"
  std::string url;
  std::string stream_url;  // optional override of the driver's stream URI
  std::string profile;
  std::string username;
  std::string password_file;  // one of these two (or none): never an inline password
  std::string credential;     // a systemd credential name in $CREDENTIALS_DIRECTORY
  Eigen::Vector3d position_enu = Eigen::Vector3d::Zero();
  LensConfig lens;
  MappingConfig mapping;
  TimeoutsConfig timeouts;
  // Passed to the driver registry (drivers/camera_connection.h DriverOptions), validated there.
  nlohmann::json driver_options = nlohmann::json::object();
};

struct StationTarget {
  std::optional<drivers::PtzPosition> position;  // explicit, or
  std::string preset;                            // a preset token
};

struct StationConfig {
  std::string name;
  std::map<std::string, StationTarget> targets;  // camera id -> target
};

struct ScheduleConfig {
  std::optional<double> interval_s;
  std::vector<int> times_of_day_min;  // minutes after 00:00 UTC
  bool daylight_only = false;
  double min_sun_elevation_deg = 0.0;
};

struct PatrolConfig {
  std::string name;
  ScheduleConfig schedule;
  std::vector<StationConfig> stations;  // explicit, or generated from the shoreline:
  std::optional<double> generate_gsd_m;
  int generate_max_stations = 24;
  // The generated plan's shore pass (PatrolPlanOptions.shore_radial_gsd_m): one-camera
  // stations that see the shore at this footprint along the line of sight; none when absent.
  std::optional<double> generate_shore_gsd_m;
  int generate_max_shore_stations = 40;
  double dwell_s = 0.0;
  double speed = 1.0;
};

struct RetentionConfig {
  double max_age_days = 180.0;
  double max_total_mb = 2048.0;
};

struct StorageConfig {
  std::string database;
  std::string image_dir;
  RetentionConfig retention;
};

struct ApiConfig {
  std::string bind = "127.0.0.1";
  int port = 8080;
  std::string token_file;  // write endpoints are refused when empty
  std::string web_dir;     // optional dashboard
};

struct MeasurementConfig {
  // "stereo": the measure/ pipeline. "fixed": reports fixed_area_m2 (tests and dry runs only).
  std::string method = "stereo";
  double fixed_area_m2 = 0.0;
};

struct Config {
  std::string source;  // file it came from
  SiteConfig site;
  std::vector<CameraConfig> cameras;
  std::vector<PatrolConfig> patrols;
  StorageConfig storage;
  ApiConfig api;
  MeasurementConfig measurement;
  std::string log_level = "info";

  const CameraConfig* FindCamera(const std::string& id) const;
  const PatrolConfig* FindPatrol(const std::string& name) const;
};

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& source, std::vector<ConfigIssue> issues);
  const std::vector<ConfigIssue>& issues() const { return issues_; }

 private:
  std::vector<ConfigIssue> issues_;
};

// Parses and validates; relative paths are resolved against base_dir. Issues are appended.
// known_keys (optional): every key the parser would accept at the objects present in the text
// (JsonChecker::RecordKnownKeys).
Config ParseConfig(const std::string& json_text, const std::string& source,
                   const std::string& base_dir, std::vector<ConfigIssue>* issues,
                   std::set<std::string>* known_keys = nullptr);
// Reads the file; throws ConfigError with every issue found.
Config LoadConfig(const std::string& path);

// The camera's password from password_file or $CREDENTIALS_DIRECTORY/credential ("" if none).
// Throws std::runtime_error naming the file (never the content).
std::string ReadCameraPassword(const CameraConfig& camera);

}  // namespace icewatch::daemon
