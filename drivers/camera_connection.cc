#include "drivers/camera_connection.h"

#include <cmath>
#include <set>
#include <stdexcept>

namespace icewatch::drivers {

namespace {

[[noreturn]] void Bad(const CameraConnection& c, const std::string& key, const std::string& why) {
  throw std::invalid_argument("camera '" + c.camera_id + "': options." + key + ": " + why);
}

double Number(const CameraConnection& c, const nlohmann::json& o, const std::string& key,
              double fallback, double min, double max) {
  if (!o.contains(key)) return fallback;
  const auto& v = o.at(key);
  if (!v.is_number()) Bad(c, key, "expected a number, got " + v.dump());
  const double value = v.get<double>();
  if (!std::isfinite(value) || value < min || value > max) {
    Bad(c, key,
        "value " + v.dump() + " is outside [" + std::to_string(min) + ", " + std::to_string(max) +
            "]");
  }
  return value;
}

bool Bool(const CameraConnection& c, const nlohmann::json& o, const std::string& key,
          bool fallback) {
  if (!o.contains(key)) return fallback;
  if (!o.at(key).is_boolean()) Bad(c, key, "expected true or false, got " + o.at(key).dump());
  return o.at(key).get<bool>();
}

onvif::Range RangeOf(const CameraConnection& c, const nlohmann::json& o, const std::string& key,
                     onvif::Range fallback) {
  if (!o.contains(key)) return fallback;
  const auto& v = o.at(key);
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number()) {
    Bad(c, key, "expected [min_deg, max_deg], got " + v.dump());
  }
  onvif::Range r{v[0].get<double>(), v[1].get<double>()};
  if (!(r.max > r.min)) Bad(c, key, "max must exceed min, got " + v.dump());
  return r;
}

std::chrono::milliseconds Ms(const CameraConnection& c, const nlohmann::json& o,
                             const std::string& key, std::chrono::milliseconds fallback) {
  return std::chrono::milliseconds(
      static_cast<long long>(Number(c, o, key, static_cast<double>(fallback.count()), 1.0, 3.6e6)));
}

}  // namespace

void DriverOptions::Check() const {
  mapping.Check();
  http.Check();
  if (stable_position.count() <= 0 || idle_timeout < stable_position ||
      poll_interval.count() <= 0) {
    throw std::invalid_argument(
        "driver options: need stable_position_ms > 0, idle_timeout_ms >= stable_position_ms, "
        "poll_interval_ms > 0");
  }
}

DriverOptions ParseDriverOptions(const CameraConnection& connection) {
  const nlohmann::json& o = connection.options;
  if (!o.is_object()) {
    throw std::invalid_argument("camera '" + connection.camera_id +
                                "': options must be a JSON object, got " + o.dump());
  }
  static const std::set<std::string> kKnown = {"profile",
                                               "soap11_fallback",
                                               "password_text",
                                               "pan_range_deg",
                                               "tilt_range_deg",
                                               "pan_direction",
                                               "tilt_direction",
                                               "connect_timeout_ms",
                                               "timeout_ms",
                                               "http_auth",
                                               "stable_position_ms",
                                               "idle_timeout_ms",
                                               "poll_interval_ms",
                                               "position_tolerance_deg",
                                               "channel",
                                               "max_zoom_ratio",
                                               "stream_uri",
                                               "snapshot_uri"};
  for (const auto& [key, value] : o.items()) {
    if (kKnown.count(key) == 0) Bad(connection, key, "unknown option");
  }
  DriverOptions d;
  if (o.contains("profile")) {
    if (!o.at("profile").is_string()) Bad(connection, "profile", "expected a profile token string");
    d.profile = o.at("profile").get<std::string>();
  }
  for (const char* key : {"stream_uri", "snapshot_uri"}) {
    if (!o.contains(key)) continue;
    if (!o.at(key).is_string()) Bad(connection, key, "expected a URL string");
    (std::string(key) == "stream_uri" ? d.stream_uri : d.snapshot_uri) =
        o.at(key).get<std::string>();
  }
  d.soap11_fallback = Bool(connection, o, "soap11_fallback", false);
  d.password_text = Bool(connection, o, "password_text", false);
  d.pan_range_configured = o.contains("pan_range_deg");
  d.tilt_range_configured = o.contains("tilt_range_deg");
  d.mapping.pan_deg = RangeOf(connection, o, "pan_range_deg", d.mapping.pan_deg);
  d.mapping.tilt_deg = RangeOf(connection, o, "tilt_range_deg", d.mapping.tilt_deg);
  for (const char* key : {"pan_direction", "tilt_direction"}) {
    const double v = Number(connection, o, key, 1.0, -1.0, 1.0);
    if (v != 1.0 && v != -1.0) Bad(connection, key, "must be 1 or -1");
    (std::string(key) == "pan_direction" ? d.mapping.pan_direction : d.mapping.tilt_direction) =
        static_cast<int>(v);
  }
  d.http.user = connection.user;
  d.http.password = connection.password;
  d.http.connect_timeout = Ms(connection, o, "connect_timeout_ms", d.http.connect_timeout);
  d.http.total_timeout = Ms(connection, o, "timeout_ms", d.http.total_timeout);
  if (o.contains("http_auth")) {
    const auto& v = o.at("http_auth");
    const std::string s = v.is_string() ? v.get<std::string>() : "";
    if (s == "digest")
      d.http.auth = http::AuthMethod::kDigest;
    else if (s == "basic")
      d.http.auth = http::AuthMethod::kBasic;
    else if (s == "any")
      d.http.auth = http::AuthMethod::kAny;
    else if (s == "none")
      d.http.auth = http::AuthMethod::kNone;
    else
      Bad(connection, "http_auth", "expected digest|basic|any|none, got " + v.dump());
  }
  d.stable_position = Ms(connection, o, "stable_position_ms", d.stable_position);
  d.idle_timeout = Ms(connection, o, "idle_timeout_ms", d.idle_timeout);
  d.poll_interval = Ms(connection, o, "poll_interval_ms", d.poll_interval);
  d.position_tolerance_deg = Number(connection, o, "position_tolerance_deg", 0.05, 0.0, 10.0);
  d.channel = static_cast<int>(Number(connection, o, "channel", 1, 1, 256));
  d.max_zoom_ratio = Number(connection, o, "max_zoom_ratio", 30.0, 1.0, 1000.0);
  try {
    d.Check();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("camera '" + connection.camera_id + "': " + e.what());
  }
  return d;
}

}  // namespace icewatch::drivers
