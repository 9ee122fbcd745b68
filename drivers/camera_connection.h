// How to reach one camera: what the config gives the driver registry.
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>

#include "drivers/http/http_client.h"
#include "drivers/onvif/position_space.h"

namespace icewatch::drivers {

struct CameraConnection {
  std::string camera_id;
  std::string driver;  // "onvif", "hikvision", "dahua" (see ListDrivers())
  std::string url;     // ONVIF device service URL, or the camera's http://host[:port]
  std::string user;
  std::string password;
  nlohmann::json options = nlohmann::json::object();  // see DriverOptions
};

// The typed view of CameraConnection::options. Keys (all optional):
//   profile (string), soap11_fallback (bool), password_text (bool),
//   pan_range_deg [min,max], tilt_range_deg [min,max], pan_direction (1|-1), tilt_direction,
//   connect_timeout_ms, timeout_ms, http_auth ("digest"|"basic"|"any"|"none"),
//   stable_position_ms, idle_timeout_ms, poll_interval_ms, position_tolerance_deg,
//   channel (int, ISAPI/Dahua), max_zoom_ratio (ISAPI/Dahua: optical zoom at zoom = 1),
//   stream_uri, snapshot_uri (override what the driver derives or the camera advertises).
struct DriverOptions {
  std::string profile;
  bool soap11_fallback = false;
  bool password_text = false;
  onvif::PositionMapping mapping;
  bool pan_range_configured = false;  // else ONVIF takes the advertised degree space's range
  bool tilt_range_configured = false;
  http::HttpOptions http;
  std::chrono::milliseconds stable_position{1500};
  std::chrono::milliseconds idle_timeout{30000};
  std::chrono::milliseconds poll_interval{200};
  double position_tolerance_deg = 0.05;
  int channel = 1;
  double max_zoom_ratio = 30.0;
  std::string stream_uri;
  std::string snapshot_uri;
  void Check() const;
};

// Throws std::invalid_argument naming the camera and the JSON path of a bad option.
DriverOptions ParseDriverOptions(const CameraConnection& connection);

}  // namespace icewatch::drivers
