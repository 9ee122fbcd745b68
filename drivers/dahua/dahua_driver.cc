#include "drivers/dahua/dahua_driver.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>

#include "drivers/vendor_http.h"

namespace icewatch::drivers::dahua {

namespace {

std::string DescribeDahuaError(const std::string& body) {
  std::string t = body.substr(0, 100);
  std::replace(t.begin(), t.end(), '\n', ' ');
  std::replace(t.begin(), t.end(), '\r', ' ');
  return t;
}

template <typename F>
auto Parsed(const std::string& camera, const std::string& operation, F&& parse) {
  try {
    return parse();
  } catch (const xml::ParseError& e) {
    throw DriverError(ErrorKind::kMalformedReply, camera, operation, e.what());
  }
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", v);
  return buf;
}

std::string UrlEncode(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof(buf), "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

}  // namespace

DahuaDriver::DahuaDriver(const CameraConnection& connection)
    : camera_id_(connection.camera_id),
      options_(ParseDriverOptions(connection)),
      base_(http::ParseUrl(connection.url)),
      http_(connection.camera_id, options_.http) {
  if (base_.scheme != "http" && base_.scheme != "https") {
    throw std::invalid_argument("Dahua url '" + connection.url + "' must be http:// or https://");
  }
  base_.path.clear();
}

Capabilities DahuaDriver::capabilities() const {
  Capabilities c;
  c.absolute_move = true;
  c.presets = true;
  c.move_status = true;  // status.MoveStatus where the firmware reports it
  c.position_readback = true;
  c.snapshot = true;
  c.stream = true;
  return c;
}

std::string DahuaDriver::Get(const std::string& path_and_query, const std::string& operation) {
  http::HttpRequest r;
  r.url = base_.ToString() + path_and_query;
  return VendorRequest(http_, r, operation, DescribeDahuaError);
}

void DahuaDriver::Control(const std::string& query, const std::string& operation) {
  const std::string reply =
      Get("/cgi-bin/ptz.cgi?" + query + "&channel=" + std::to_string(options_.channel), operation);
  try {
    ParseDahuaOk(reply);
  } catch (const xml::ParseError& e) {
    throw DriverError(ErrorKind::kFault, camera_id_, operation, e.what());
  }
}

void DahuaDriver::Connect() { GetStatus(); }

PtzStatus DahuaDriver::GetStatus() {
  const std::string reply = Get(
      "/cgi-bin/ptz.cgi?action=getStatus&channel=" + std::to_string(options_.channel), "GetStatus");
  PtzStatus status;
  status.received_at = Clock::now();
  const DahuaStatus s = Parsed(camera_id_, "GetStatus", [&] { return ParseDahuaStatus(reply); });
  double pan = options_.mapping.pan_direction * s.pan_deg;
  while (pan > options_.mapping.pan_deg.max) pan -= 360.0;
  while (pan < options_.mapping.pan_deg.min) pan += 360.0;
  status.position.pan_deg = pan;
  status.position.tilt_deg = options_.mapping.tilt_direction * s.tilt_deg;
  const double ratio = s.zoom.value_or(1.0);
  status.position.zoom = options_.max_zoom_ratio > 1.0
                             ? std::clamp((ratio - 1.0) / (options_.max_zoom_ratio - 1.0), 0.0, 1.0)
                             : 0.0;
  if (s.move_status == "Idle")
    status.move_status = MoveStatus::kIdle;
  else if (s.move_status == "Moving")
    status.move_status = MoveStatus::kMoving;
  else
    status.move_status = MoveStatus::kUnknown;
  return status;
}

void DahuaDriver::AbsoluteMove(const PtzPosition& target, double speed) {
  double pan = std::fmod(options_.mapping.pan_direction * target.pan_deg, 360.0);
  if (pan < 0) pan += 360.0;
  const double zoom = 1.0 + std::clamp(target.zoom, 0.0, 1.0) * (options_.max_zoom_ratio - 1.0);
  const int arg4 = static_cast<int>(std::lround(std::clamp(speed, 0.0, 1.0) * 7.0)) + 1;  // 1..8
  Control("action=start&code=PositionABS&arg1=" + Num(pan) +
              "&arg2=" + Num(options_.mapping.tilt_direction * target.tilt_deg) +
              "&arg3=" + Num(zoom) + "&arg4=" + std::to_string(arg4),
          "AbsoluteMove");
}

void DahuaDriver::Stop() { Control("action=stop&code=Up&arg1=0&arg2=0&arg3=0", "Stop"); }

std::vector<Preset> DahuaDriver::GetPresets() {
  const std::string reply =
      Get("/cgi-bin/ptz.cgi?action=getPresets&channel=" + std::to_string(options_.channel),
          "GetPresets");
  const auto presets = Parsed(camera_id_, "GetPresets", [&] { return ParseDahuaPresets(reply); });
  std::vector<Preset> out;
  for (const auto& p : presets) out.push_back({p.index, p.name, std::nullopt});
  return out;
}

void DahuaDriver::GotoPreset(const std::string& token, double /*speed*/) {
  Control("action=start&code=GotoPreset&arg1=0&arg2=" + UrlEncode(token) + "&arg3=0", "GotoPreset");
}

std::string DahuaDriver::SetPreset(const std::string& name) {
  const std::string id = PresetIdFor(name, GetPresets());
  Control("action=start&code=SetPreset&arg1=0&arg2=" + UrlEncode(id) + "&arg3=0", "SetPreset");
  return id;
}

std::string DahuaDriver::StreamUri() {
  if (!options_.stream_uri.empty()) return options_.stream_uri;
  return "rtsp://" + base_.host +
         ":554/cam/realmonitor?channel=" + std::to_string(options_.channel) + "&subtype=0";
}

std::string DahuaDriver::SnapshotUri() {
  if (!options_.snapshot_uri.empty()) return options_.snapshot_uri;
  return base_.ToString() + "/cgi-bin/snapshot.cgi?channel=" + std::to_string(options_.channel);
}

nlohmann::json DahuaDriver::Describe() const {
  return {{"driver", "dahua"},
          {"channel", options_.channel},
          {"position_units", "degrees (PositionABS arg1 pan 0..360, arg2 tilt), zoom multiple"},
          {"max_zoom_ratio", options_.max_zoom_ratio}};
}

}  // namespace icewatch::drivers::dahua
