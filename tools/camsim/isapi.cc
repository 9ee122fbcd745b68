#include "tools/camsim/isapi.h"

#include <algorithm>
#include <cmath>
#include <pugixml.hpp>
#include <regex>

#include "tools/camsim/snapshot.h"
#include "tools/camsim/soap_envelope.h"

namespace icewatch::camsim {
namespace {

constexpr const char* kNs = "http://www.hikvision.com/ver20/XMLSchema";
const std::string kPtzPrefix = "/ISAPI/PTZCtrl/channels/1";
const std::string kPicture = "/ISAPI/Streaming/channels/101/picture";

HttpReply Status(int http, const std::string& url, int code, const std::string& text,
                 const std::string& sub) {
  HttpReply r;
  r.status = http;
  r.body = std::string(
               "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ResponseStatus version=\"2.0\" "
               "xmlns=\"") +
           kNs + "\"><requestURL>" + XmlEscape(url) + "</requestURL><statusCode>" +
           std::to_string(code) + "</statusCode><statusString>" + text +
           "</statusString><subStatusCode>" + sub + "</subStatusCode></ResponseStatus>\n";
  return r;
}

HttpReply Ok(const std::string& url) { return Status(200, url, 1, "OK", "ok"); }
HttpReply BadXml(const std::string& url) {
  return Status(400, url, 5, "Invalid XML Format", "badXmlFormat");
}
HttpReply BadParam(const std::string& url) {
  return Status(400, url, 6, "Invalid XML Content", "badParameters");
}

HttpReply Xml(const std::string& inner) {
  HttpReply r;
  r.body = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" + inner + "\n";
  return r;
}

bool ParseIntChild(const pugi::xml_node& n, const char* name, double* out) {
  const pugi::xml_node c = ChildByLocal(n, name);
  if (!c) return false;
  const std::string t = c.text().get();
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::string PresetXml(const PresetEntry& p) {
  return "<PTZPreset><id>" + XmlEscape(p.token) + "</id><presetName>" + XmlEscape(p.name) +
         "</presetName><enabled>true</enabled></PTZPreset>";
}

}  // namespace

double ZoomRatio(const sim::Curve& curve, double zoom) {
  if (curve.empty()) return 1.0 + 29.0 * zoom;
  return sim::Interpolate(curve, zoom) / sim::Interpolate(curve, 0.0);
}

double ZoomFromRatio(const sim::Curve& curve, double ratio) {
  double lo = 0.0, hi = 1.0;  // the curve is monotonic: bisect
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ZoomRatio(curve, mid) < ratio ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

bool IsIsapiPath(const std::string& path) { return path.rfind("/ISAPI/", 0) == 0; }

HttpReply HandleIsapi(const CameraContext& camera, const std::string& method,
                      const std::string& path, const std::string& body) {
  CameraBackend& head = *camera.backend;
  const Clock::time_point now = camera.clock->Now();
  if (path == kPicture && method == "GET") {
    HttpReply r;
    r.content_type = "image/jpeg";
    r.body = EncodeJpeg(head.Frame(now), camera.jpeg_quality);
    return r;
  }
  if (path == kPtzPrefix + "/status" && method == "GET") {
    const PtzState s = head.StateAt(now);
    double az = std::fmod(s.reported.pan_deg, 360.0);
    if (az < 0) az += 360.0;
    return Xml(std::string("<PTZStatus version=\"2.0\" xmlns=\"") + kNs +
               "\"><AbsoluteHigh><elevation>" +
               std::to_string(std::lround(s.reported.tilt_deg * 10)) + "</elevation><azimuth>" +
               std::to_string(std::lround(az * 10) % 3600) + "</azimuth><absoluteZoom>" +
               std::to_string(std::lround(ZoomRatio(camera.zoom_curve_mm, s.reported.zoom) * 10)) +
               "</absoluteZoom></AbsoluteHigh></PTZStatus>");
  }
  if (path == kPtzPrefix + "/absolute" && method == "PUT") {
    pugi::xml_document doc;
    if (!doc.load_string(body.c_str())) return BadXml(path);
    const pugi::xml_node high = ChildByLocal(doc.document_element(), "AbsoluteHigh");
    double el = 0, az = 0, zoom = 0;
    if (!high || !ParseIntChild(high, "elevation", &el) || !ParseIntChild(high, "azimuth", &az) ||
        !ParseIntChild(high, "absoluteZoom", &zoom) || az < 0 || az >= 3600 || zoom < 10) {
      return BadParam(path);
    }
    PtzPose target;
    target.pan_deg = az / 10.0 > 180.0 ? az / 10.0 - 360.0 : az / 10.0;
    target.tilt_deg = el / 10.0;
    target.zoom = ZoomFromRatio(camera.zoom_curve_mm, zoom / 10.0);
    const PtzLimits l = head.limits();
    if (target.tilt_deg < l.tilt_min_deg || target.tilt_deg > l.tilt_max_deg) {
      return BadParam(path);
    }
    head.MoveTo(target, 1.0, now);
    return Ok(path);
  }
  if (path == kPtzPrefix + "/presets" && method == "GET") {
    std::string out = std::string("<PTZPresetList version=\"2.0\" xmlns=\"") + kNs + "\">";
    for (const PresetEntry& p : camera.presets->List()) out += PresetXml(p);
    return Xml(out + "</PTZPresetList>");
  }
  static const std::regex kPreset("^/ISAPI/PTZCtrl/channels/1/presets/([0-9]+)(/goto)?$");
  std::smatch m;
  if (std::regex_match(path, m, kPreset)) {
    const std::string id = m[1];
    const bool go = m[2].matched;
    if (go && method == "PUT") {
      const auto p = camera.presets->Find(id);
      if (!p) return Status(404, path, 4, "Invalid Operation", "presetNotExist");
      head.MoveTo(p->pose, 1.0, now);
      return Ok(path);
    }
    if (go) return Status(405, path, 4, "Invalid Operation", "methodNotAllowed");
    if (method == "GET") {
      const auto p = camera.presets->Find(id);
      if (!p) return Status(404, path, 4, "Invalid Operation", "presetNotExist");
      return Xml(PresetXml(*p));
    }
    if (method == "PUT") {
      std::string name;
      if (!body.empty()) {
        pugi::xml_document doc;
        if (!doc.load_string(body.c_str())) return BadXml(path);
        name = ChildText(doc.document_element(), "presetName", "");
      }
      if (camera.presets->Set(id, name, head.StateAt(now).reported).empty()) {
        return Status(400, path, 4, "Invalid Operation", "presetFull");
      }
      return Ok(path);
    }
    if (method == "DELETE") {
      if (!camera.presets->Remove(id)) {
        return Status(404, path, 4, "Invalid Operation", "presetNotExist");
      }
      return Ok(path);
    }
    return Status(405, path, 4, "Invalid Operation", "methodNotAllowed");
  }
  return Status(404, path, 4, "Invalid Operation", "notSupport");
}

}  // namespace icewatch::camsim
