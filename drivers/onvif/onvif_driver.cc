#include "drivers/onvif/onvif_driver.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cstdio>

namespace icewatch::drivers::onvif {

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6f", v);
  return buf;
}


template <typename F>
auto Parsed(const std::string& camera, const std::string& operation, F&& parse) {
  try {
    return parse();
  } catch (const xml::ParseError& e) {
    throw DriverError(ErrorKind::kMalformedReply, camera, operation, e.what());
  }
}

http::Url DeviceUrl(const std::string& url) {
  http::Url u = http::ParseUrl(url);
  if (u.scheme != "http" && u.scheme != "https") {
    throw std::invalid_argument("ONVIF url '" + url + "' must be http:// or https://");
  }
  if (u.path == "/") u.path = "/onvif/device_service";
  return u;
}

MoveStatus ToMoveStatus(const std::string& pan_tilt, const std::string& zoom) {
  auto upper = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
  };
  const std::string pt = upper(pan_tilt), z = upper(zoom);
  if (pt == "MOVING" || z == "MOVING") return MoveStatus::kMoving;
  if (pt == "IDLE" && (z.empty() || z == "IDLE" || z == "UNKNOWN")) return MoveStatus::kIdle;
  if (pt.empty() && z == "IDLE") return MoveStatus::kIdle;
  return MoveStatus::kUnknown;
}

}  // namespace

OnvifDriver::OnvifDriver(const CameraConnection& connection)
    : camera_id_(connection.camera_id),
      options_(ParseDriverOptions(connection)),
      device_url_(DeviceUrl(connection.url)),
      http_(connection.camera_id,
            [&] {
              http::HttpOptions o = options_.http;
              o.auth_after_challenge = true;  // WS-Security first; HTTP digest when challenged
              return o;
            }()),
      soap_(&http_, SoapOptions{connection.user, connection.password, options_.password_text,
                                options_.soap11_fallback}) {}

Capabilities OnvifDriver::capabilities() const {
  Capabilities c;
  c.absolute_move = true;
  c.presets = true;
  c.move_status = true;  // when reported; WaitIdle also watches the position
  c.position_readback = true;
  c.device_time = true;
  c.snapshot = true;
  c.stream = true;
  return c;
}

std::string OnvifDriver::Call(const std::string& ns, const std::string& operation,
                              const std::string& inner, bool authenticate) {
  auto it = xaddrs_.find(ns);
  const std::string xaddr = it != xaddrs_.end() ? it->second : device_url_.ToString();
  return soap_.Call(xaddr, ns, operation, inner, authenticate);
}

void OnvifDriver::RequireConnected(const std::string& /*operation*/) {
  if (!connected_) Connect();
}

void OnvifDriver::Connect() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (connected_) return;
  const std::string device_xaddr = device_url_.ToString();
  xaddrs_.clear();

  // 1. Clock offset, unauthenticated (WS-Security digests embed the camera's time).
  try {
    const auto sent = Clock::now();
    const std::string reply =
        soap_.Call(device_xaddr, kNsDevice, "GetSystemDateAndTime", "", /*authenticate=*/false);
    const auto received = Clock::now();
    const auto device =
        Parsed(camera_id_, "GetSystemDateAndTime", [&] { return ParseSystemDateAndTime(reply); });
    const auto local = sent + (received - sent) / 2;
    soap_.SetClockOffset(std::chrono::duration_cast<std::chrono::milliseconds>(device - local));
    if (std::chrono::abs(soap_.clock_offset()) > std::chrono::seconds(5)) {
      spdlog::warn("[{}] camera clock is {} ms off ours; WS-Security uses the camera's clock",
                   camera_id_, soap_.clock_offset().count());
    }
  } catch (const DriverError& e) {
    if (e.kind() == ErrorKind::kUnreachable || e.kind() == ErrorKind::kTimeout) throw;
    spdlog::warn("[{}] GetSystemDateAndTime failed ({}); assuming the camera's clock is ours",
                 camera_id_, e.what());
  }

  // 2. Services (GetCapabilities for older firmware), addresses made usable.
  std::map<std::string, std::string> advertised;
  try {
    const std::string reply = soap_.Call(device_xaddr, kNsDevice, "GetServices",
                                         "<IncludeCapability>false</IncludeCapability>");
    advertised = Parsed(camera_id_, "GetServices", [&] { return ParseServices(reply); });
  } catch (const DriverError& e) {
    if (e.kind() != ErrorKind::kFault && e.kind() != ErrorKind::kMalformedReply &&
        e.kind() != ErrorKind::kUnsupported) {
      throw;
    }
    spdlog::info("[{}] GetServices failed ({}); trying GetCapabilities", camera_id_, e.what());
    const std::string reply =
        soap_.Call(device_xaddr, kNsDevice, "GetCapabilities", "<Category>All</Category>");
    advertised = Parsed(camera_id_, "GetCapabilities", [&] { return ParseCapabilities(reply); });
    used_capabilities_fallback_ = true;
  }
  for (const auto& [ns, xaddr] : advertised) {
    try {
      const std::string usable = http::RewriteDeviceUrl(xaddr, device_url_);
      if (usable != xaddr) {
        spdlog::info("[{}] service {} advertised at {}, using {}", camera_id_, ns, xaddr, usable);
      }
      xaddrs_[ns] = usable;
    } catch (const std::invalid_argument& e) {
      spdlog::warn("[{}] ignoring unusable XAddr for {}: {}", camera_id_, ns, e.what());
    }
  }
  xaddrs_[kNsDevice] = device_xaddr;  // the address that worked
  if (xaddrs_.count(kNsMedia) == 0) {
    throw DriverError(ErrorKind::kUnsupported, camera_id_, "GetServices",
                      "camera advertises no media service");
  }
  if (xaddrs_.count(kNsPtz) == 0) {
    throw DriverError(ErrorKind::kUnsupported, camera_id_, "GetServices",
                      "camera advertises no PTZ service");
  }

  // 3. Device information (for the record; not essential).
  try {
    const std::string reply = Call(kNsDevice, "GetDeviceInformation", "");
    device_info_ =
        Parsed(camera_id_, "GetDeviceInformation", [&] { return ParseDeviceInformation(reply); });
  } catch (const DriverError& e) {
    if (e.kind() == ErrorKind::kAuth) throw;
    spdlog::warn("[{}] GetDeviceInformation failed: {}", camera_id_, e.what());
  }

  // 4. Profile: the configured token, else the first with a PTZ configuration.
  {
    const std::string reply = Call(kNsMedia, "GetProfiles", "");
    profiles_ = Parsed(camera_id_, "GetProfiles", [&] { return ParseProfiles(reply); });
    const MediaProfile* chosen = nullptr;
    for (const auto& p : profiles_) {
      if (!options_.profile.empty() ? p.token == options_.profile
                                    : !p.ptz_configuration_token.empty()) {
        chosen = &p;
        break;
      }
    }
    if (chosen == nullptr) {
      std::string tokens;
      for (const auto& p : profiles_) tokens += (tokens.empty() ? "" : ", ") + p.token;
      throw DriverError(ErrorKind::kUnsupported, camera_id_, "GetProfiles",
                        options_.profile.empty()
                            ? "no media profile has a PTZ configuration (profiles: " + tokens + ")"
                            : "configured profile '" + options_.profile +
                                  "' not found (profiles: " + tokens + ")");
    }
    profile_ = *chosen;
  }

  // 5. Position spaces: GetNodes, else the configuration's options.
  PtzSpaces spaces;
  try {
    const std::string reply = Call(kNsPtz, "GetNodes", "");
    nodes_ = Parsed(camera_id_, "GetNodes", [&] { return ParseNodes(reply); });
    const PtzNode* node = &nodes_.front();
    for (const auto& n : nodes_) {
      if (n.token == profile_.ptz_node_token) node = &n;
    }
    spaces = node->spaces;
  } catch (const DriverError& e) {
    if (e.kind() == ErrorKind::kAuth || profile_.ptz_configuration_token.empty()) throw;
    spdlog::info("[{}] GetNodes failed ({}); trying GetConfigurationOptions", camera_id_, e.what());
  }
  if (spaces.absolute_pan_tilt.empty() && !profile_.ptz_configuration_token.empty()) {
    try {
      const std::string reply =
          Call(kNsPtz, "GetConfigurationOptions",
               "<ConfigurationToken>" + xml::Escape(profile_.ptz_configuration_token) +
                   "</ConfigurationToken>");
      spaces = Parsed(camera_id_, "GetConfigurationOptions",
                      [&] { return ParseConfigurationOptions(reply); });
    } catch (const DriverError& e) {
      if (e.kind() == ErrorKind::kAuth) throw;
      spdlog::warn("[{}] no position spaces advertised ({}); assuming the generic spaces",
                   camera_id_, e.what());
    }
  }
  plan_ = PlanSpaces(spaces);
  // A status may come in the generic space although a degree space is advertised; unless the
  // config says otherwise, the generic space spans the degree space's range.
  if (plan_.pan_tilt_degrees) {
    if (!options_.pan_range_configured) {
      options_.mapping.pan_deg = {plan_.pan_tilt.x.min, plan_.pan_tilt.x.max};
    }
    if (!options_.tilt_range_configured) {
      options_.mapping.tilt_deg = {plan_.pan_tilt.y.min, plan_.pan_tilt.y.max};
    }
  }
  connected_ = true;
  spdlog::info("[{}] ONVIF connected: profile {}, pan/tilt space {}{}", camera_id_, profile_.token,
               plan_.pan_tilt.uri, soap_.using_soap11() ? " (SOAP 1.1)" : "");
}

PtzPosition OnvifDriver::ToDegreesChecked(const OnvifPtzStatus& s,
                                          const std::string& operation) const {
  if (!s.pan || !s.tilt) {
    throw DriverError(ErrorKind::kMalformedReply, camera_id_, operation,
                      "reply has no Position/PanTilt");
  }
  const double zoom = s.zoom.value_or(last_zoom_.value_or(plan_.zoom.x.min));
  return ToDegrees(*s.pan, *s.tilt, zoom, s.pan_tilt_space, plan_, options_.mapping);
}

PtzStatus OnvifDriver::GetStatus() {
  RequireConnected("GetStatus");
  const std::string reply =
      Call(kNsPtz, "GetStatus", "<ProfileToken>" + xml::Escape(profile_.token) + "</ProfileToken>");
  PtzStatus status;
  status.received_at = Clock::now();
  const OnvifPtzStatus s = Parsed(camera_id_, "GetStatus", [&] { return ParsePtzStatus(reply); });
  std::lock_guard<std::mutex> lock(mutex_);
  status.position = ToDegreesChecked(s, "GetStatus");
  if (s.zoom) last_zoom_ = s.zoom;
  status.move_status = ToMoveStatus(s.move_pan_tilt, s.move_zoom);
  status.device_time = s.utc_time;
  return status;
}

std::string OnvifDriver::SpeedXml(double speed) const {
  const double v = std::clamp(speed, 0.0, 1.0);
  return "<Speed><tt:PanTilt x=\"" + Num(v) + "\" y=\"" + Num(v) + "\"/>" +
         (plan_.has_zoom ? "<tt:Zoom x=\"" + Num(v) + "\"/>" : std::string()) + "</Speed>";
}

void OnvifDriver::AbsoluteMove(const PtzPosition& target, double speed) {
  RequireConnected("AbsoluteMove");
  const SpacePosition s = FromDegrees(target, plan_, options_.mapping);
  std::string position = "<Position><tt:PanTilt x=\"" + Num(s.x) + "\" y=\"" + Num(s.y) +
                         "\" space=\"" + xml::Escape(plan_.pan_tilt.uri) + "\"/>";
  if (plan_.has_zoom) {
    position += "<tt:Zoom x=\"" + Num(s.zoom) + "\" space=\"" + xml::Escape(plan_.zoom.uri) + "\"/>";
  }
  position += "</Position>";
  Call(kNsPtz, "AbsoluteMove",
       "<ProfileToken>" + xml::Escape(profile_.token) + "</ProfileToken>" + position + SpeedXml(speed));
}

void OnvifDriver::Stop() {
  RequireConnected("Stop");
  Call(kNsPtz, "Stop",
       "<ProfileToken>" + xml::Escape(profile_.token) +
           "</ProfileToken><PanTilt>true</PanTilt><Zoom>true</Zoom>");
}

std::vector<Preset> OnvifDriver::GetPresets() {
  RequireConnected("GetPresets");
  const std::string reply =
      Call(kNsPtz, "GetPresets", "<ProfileToken>" + xml::Escape(profile_.token) + "</ProfileToken>");
  const auto presets = Parsed(camera_id_, "GetPresets", [&] { return ParsePresets(reply); });
  std::vector<Preset> out;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& p : presets) {
    Preset preset{p.token, p.name, std::nullopt};
    if (p.position.pan && p.position.tilt) {
      preset.position = ToDegreesChecked(p.position, "GetPresets");
    }
    out.push_back(preset);
  }
  return out;
}

void OnvifDriver::GotoPreset(const std::string& token, double speed) {
  RequireConnected("GotoPreset");
  Call(kNsPtz, "GotoPreset",
       "<ProfileToken>" + xml::Escape(profile_.token) + "</ProfileToken><PresetToken>" + xml::Escape(token) +
           "</PresetToken>" + SpeedXml(speed));
}

std::string OnvifDriver::SetPreset(const std::string& name) {
  RequireConnected("SetPreset");
  const std::string reply =
      Call(kNsPtz, "SetPreset",
           "<ProfileToken>" + xml::Escape(profile_.token) + "</ProfileToken><PresetName>" +
               xml::Escape(name) + "</PresetName>");
  return Parsed(camera_id_, "SetPreset", [&] { return ParseSetPresetToken(reply); });
}

std::string OnvifDriver::StreamUri() {
  if (!options_.stream_uri.empty()) return options_.stream_uri;
  RequireConnected("GetStreamUri");
  if (stream_uri_.empty()) {
    const std::string reply =
        Call(kNsMedia, "GetStreamUri",
             "<StreamSetup><tt:Stream>RTP-Unicast</tt:Stream><tt:Transport><tt:Protocol>RTSP"
             "</tt:Protocol></tt:Transport></StreamSetup><ProfileToken>" +
                 xml::Escape(profile_.token) + "</ProfileToken>");
    const std::string uri =
        Parsed(camera_id_, "GetStreamUri", [&] { return ParseMediaUri(reply); });
    stream_uri_ = http::RewriteDeviceUrl(uri, device_url_);
  }
  return stream_uri_;
}

std::string OnvifDriver::SnapshotUri() {
  if (!options_.snapshot_uri.empty()) return options_.snapshot_uri;
  RequireConnected("GetSnapshotUri");
  if (snapshot_uri_.empty()) {
    const std::string reply = Call(kNsMedia, "GetSnapshotUri",
                                   "<ProfileToken>" + xml::Escape(profile_.token) + "</ProfileToken>");
    const std::string uri =
        Parsed(camera_id_, "GetSnapshotUri", [&] { return ParseMediaUri(reply); });
    snapshot_uri_ = http::RewriteDeviceUrl(uri, device_url_);
  }
  return snapshot_uri_;
}

nlohmann::json OnvifDriver::Describe() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json j;
  j["driver"] = "onvif";
  j["clock_offset_ms"] = soap_.clock_offset().count();
  j["soap_version"] = soap_.using_soap11() ? "1.1" : "1.2";
  j["services_from"] = used_capabilities_fallback_ ? "GetCapabilities" : "GetServices";
  j["services"] = xaddrs_;
  if (device_info_) {
    j["device"] = {{"manufacturer", device_info_->manufacturer},
                   {"model", device_info_->model},
                   {"firmware", device_info_->firmware_version},
                   {"serial", device_info_->serial_number},
                   {"hardware_id", device_info_->hardware_id}};
  }
  j["profiles"] = nlohmann::json::array();
  for (const auto& p : profiles_) {
    j["profiles"].push_back({{"token", p.token},
                             {"name", p.name},
                             {"ptz", !p.ptz_configuration_token.empty()},
                             {"encoding", p.encoding},
                             {"width", p.width},
                             {"height", p.height}});
  }
  j["profile"] = profile_.token;
  j["pan_tilt_space"] = {{"uri", plan_.pan_tilt.uri},
                         {"degrees", plan_.pan_tilt_degrees},
                         {"x", {plan_.pan_tilt.x.min, plan_.pan_tilt.x.max}},
                         {"y", {plan_.pan_tilt.y.min, plan_.pan_tilt.y.max}}};
  j["zoom_space"] = {{"uri", plan_.zoom.uri},
                     {"advertised", plan_.has_zoom},
                     {"range", {plan_.zoom.x.min, plan_.zoom.x.max}}};
  return j;
}

}  // namespace icewatch::drivers::onvif
