#include "drivers/hikvision/isapi_driver.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>

#include "drivers/vendor_http.h"

namespace icewatch::drivers::hikvision {

namespace {

std::string DescribeIsapiError(const std::string& body) {
  const auto s = ParseIsapiResponseStatus(body);
  if (!s) return {};
  return "ResponseStatus " + std::to_string(s->status_code) + " " + s->status_string +
         (s->sub_status_code.empty() ? "" : " (" + s->sub_status_code + ")");
}

template <typename F>
auto Parsed(const std::string& camera, const std::string& operation, F&& parse) {
  try {
    return parse();
  } catch (const xml::ParseError& e) {
    throw DriverError(ErrorKind::kMalformedReply, camera, operation, e.what());
  }
}

http::Url BaseUrl(const std::string& url) {
  http::Url u = http::ParseUrl(url);
  if (u.scheme != "http" && u.scheme != "https") {
    throw std::invalid_argument("ISAPI url '" + url + "' must be http:// or https://");
  }
  u.path.clear();
  return u;
}

}  // namespace

PtzPosition IsapiToPosition(const IsapiPosition& p, const DriverOptions& options) {
  PtzPosition out;
  double pan = options.mapping.pan_direction * p.azimuth_deg;
  while (pan > options.mapping.pan_deg.max) pan -= 360.0;
  while (pan < options.mapping.pan_deg.min) pan += 360.0;
  out.pan_deg = pan;
  out.tilt_deg = options.mapping.tilt_direction * p.elevation_deg;
  const double ratio = p.zoom_ratio.value_or(1.0);
  out.zoom = std::clamp((ratio - 1.0) / (options.max_zoom_ratio - 1.0), 0.0, 1.0);
  if (options.max_zoom_ratio <= 1.0) out.zoom = 0.0;
  return out;
}

IsapiPosition PositionToIsapi(const PtzPosition& p, const DriverOptions& options) {
  IsapiPosition out;
  double azimuth = std::fmod(options.mapping.pan_direction * p.pan_deg, 360.0);
  if (azimuth < 0) azimuth += 360.0;
  out.azimuth_deg = azimuth;
  out.elevation_deg = options.mapping.tilt_direction * p.tilt_deg;
  out.zoom_ratio = 1.0 + std::clamp(p.zoom, 0.0, 1.0) * (options.max_zoom_ratio - 1.0);
  return out;
}

IsapiDriver::IsapiDriver(const CameraConnection& connection)
    : camera_id_(connection.camera_id),
      options_(ParseDriverOptions(connection)),
      base_(BaseUrl(connection.url)),
      http_(connection.camera_id, options_.http) {}

Capabilities IsapiDriver::capabilities() const {
  Capabilities c;
  c.absolute_move = true;
  c.presets = true;
  c.move_status = false;  // ISAPI status has no moving flag: WaitIdle watches the position
  c.position_readback = true;
  c.snapshot = true;
  c.stream = true;
  return c;
}

std::string IsapiDriver::PtzPath(const std::string& tail) const {
  return "/ISAPI/PTZCtrl/channels/" + std::to_string(options_.channel) + tail;
}

std::string IsapiDriver::Request(const std::string& method, const std::string& path,
                                 const std::string& operation, const std::string& body) {
  http::HttpRequest r;
  r.method = method;
  r.url = base_.ToString() + path;
  r.body = body;
  if (!body.empty()) r.headers = {"Content-Type: application/xml; charset=UTF-8"};
  const std::string reply = VendorRequest(http_, r, operation, DescribeIsapiError);
  if (method == "PUT") {
    // A 200 may still carry a failed ResponseStatus.
    const auto status = ParseIsapiResponseStatus(reply);
    if (status && status->status_code != 0 && status->status_code != 1) {
      throw DriverError(ErrorKind::kFault, camera_id_, operation, DescribeIsapiError(reply),
                        std::to_string(status->status_code));
    }
  }
  return reply;
}

void IsapiDriver::Connect() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (connected_) return;
  try {
    const std::string info = Request("GET", "/ISAPI/System/deviceInfo", "deviceInfo");
    pugi::xml_document doc;
    if (doc.load_buffer(info.data(), info.size())) {
      pugi::xml_node root = doc.document_element();
      model_ = xml::ChildText(root, "model");
      firmware_ = xml::ChildText(root, "firmwareVersion");
      device_name_ = xml::ChildText(root, "deviceName");
    }
  } catch (const DriverError& e) {
    if (e.kind() != ErrorKind::kUnsupported && e.kind() != ErrorKind::kFault) throw;
    spdlog::info("[{}] ISAPI deviceInfo unavailable: {}", camera_id_, e.what());
  }
  // The status read proves PTZ works with these credentials.
  const std::string reply = Request("GET", PtzPath("/status"), "GetStatus");
  Parsed(camera_id_, "GetStatus", [&] { return ParseIsapiStatus(reply); });
  connected_ = true;
}

PtzStatus IsapiDriver::GetStatus() {
  const std::string reply = Request("GET", PtzPath("/status"), "GetStatus");
  PtzStatus status;
  status.received_at = Clock::now();
  const IsapiPosition p = Parsed(camera_id_, "GetStatus", [&] { return ParseIsapiStatus(reply); });
  status.position = IsapiToPosition(p, options_);
  status.move_status = MoveStatus::kUnknown;
  return status;
}

void IsapiDriver::AbsoluteMove(const PtzPosition& target, double /*speed*/) {
  // ISAPI's absolute move has no speed: the head moves at its preset speed.
  Request("PUT", PtzPath("/absolute"), "AbsoluteMove",
          BuildIsapiAbsolute(PositionToIsapi(target, options_)));
}

void IsapiDriver::Stop() {
  Request("PUT", PtzPath("/continuous"), "Stop",
          "<PTZData><pan>0</pan><tilt>0</tilt><zoom>0</zoom></PTZData>");
}

std::vector<Preset> IsapiDriver::GetPresets() {
  const std::string reply = Request("GET", PtzPath("/presets"), "GetPresets");
  const auto presets = Parsed(camera_id_, "GetPresets", [&] { return ParseIsapiPresets(reply); });
  std::vector<Preset> out;
  for (const auto& p : presets) out.push_back({p.id, p.name, std::nullopt});
  return out;
}

void IsapiDriver::GotoPreset(const std::string& token, double /*speed*/) {
  Request("PUT", PtzPath("/presets/" + token + "/goto"), "GotoPreset");
}

std::string IsapiDriver::SetPreset(const std::string& name) {
  const std::string id = PresetIdFor(name, GetPresets());
  Request("PUT", PtzPath("/presets/" + id), "SetPreset", BuildIsapiPreset(id, name));
  return id;
}

std::string IsapiDriver::StreamUri() {
  if (!options_.stream_uri.empty()) return options_.stream_uri;
  return "rtsp://" + base_.host + ":554/Streaming/Channels/" + std::to_string(options_.channel) +
         "01";
}

std::string IsapiDriver::SnapshotUri() {
  if (!options_.snapshot_uri.empty()) return options_.snapshot_uri;
  return base_.ToString() + "/ISAPI/Streaming/channels/" + std::to_string(options_.channel) +
         "01/picture";
}

nlohmann::json IsapiDriver::Describe() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {{"driver", "hikvision"},
          {"device", {{"model", model_}, {"firmware", firmware_}, {"name", device_name_}}},
          {"channel", options_.channel},
          {"position_units", "AbsoluteHigh azimuth/elevation in 0.1 deg, absoluteZoom in 0.1x"},
          {"max_zoom_ratio", options_.max_zoom_ratio}};
}

}  // namespace icewatch::drivers::hikvision
