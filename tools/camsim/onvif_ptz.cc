// ONVIF PTZ service (ver20/ptz/wsdl) over the camera head. Spaces: see onvif_services.h.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "tools/camsim/onvif_services.h"
#include "tools/camsim/wsse.h"

namespace icewatch::camsim {
namespace {

constexpr const char* kSpaces = "http://www.onvif.org/ver10/tptz/";
const std::string kPosGenericPT = std::string(kSpaces) + "PanTiltSpaces/PositionGenericSpace";
const std::string kPosDegreesPT =
    std::string(kSpaces) + "PanTiltSpaces/SphericalPositionSpaceDegrees";
const std::string kPosGenericZ = std::string(kSpaces) + "ZoomSpaces/PositionGenericSpace";
const std::string kTransGenericPT = std::string(kSpaces) + "PanTiltSpaces/TranslationGenericSpace";
const std::string kTransDegreesPT =
    std::string(kSpaces) + "PanTiltSpaces/SphericalTranslationSpaceDegrees";
const std::string kTransGenericZ = std::string(kSpaces) + "ZoomSpaces/TranslationGenericSpace";
const std::string kVelGenericPT = std::string(kSpaces) + "PanTiltSpaces/VelocityGenericSpace";
const std::string kVelGenericZ = std::string(kSpaces) + "ZoomSpaces/VelocityGenericSpace";
const std::string kSpeedPT = std::string(kSpaces) + "PanTiltSpaces/GenericSpeedSpace";
const std::string kSpeedZ = std::string(kSpaces) + "ZoomSpaces/ZoomGenericSpeedSpace";

std::string Range(const char* axis, double lo, double hi) {
  return std::string("<tt:") + axis + "><tt:Min>" + FormatNumber(lo) + "</tt:Min><tt:Max>" +
         FormatNumber(hi) + "</tt:Max></tt:" + axis + ">";
}

std::string Space2D(const char* element, const std::string& uri, double x0, double x1, double y0,
                    double y1) {
  return std::string("<tt:") + element + "><tt:URI>" + uri + "</tt:URI>" + Range("XRange", x0, x1) +
         Range("YRange", y0, y1) + "</tt:" + element + ">";
}

std::string Space1D(const char* element, const std::string& uri, double x0, double x1) {
  return std::string("<tt:") + element + "><tt:URI>" + uri + "</tt:URI>" + Range("XRange", x0, x1) +
         "</tt:" + element + ">";
}

std::string SpacesXml(const PtzLimits& l) {
  return Space2D("AbsolutePanTiltPositionSpace", kPosGenericPT, -1, 1, -1, 1) +
         Space2D("AbsolutePanTiltPositionSpace", kPosDegreesPT, l.pan_min_deg, l.pan_max_deg,
                 l.tilt_min_deg, l.tilt_max_deg) +
         Space1D("AbsoluteZoomPositionSpace", kPosGenericZ, 0, 1) +
         Space2D("RelativePanTiltTranslationSpace", kTransGenericPT, -1, 1, -1, 1) +
         Space2D("RelativePanTiltTranslationSpace", kTransDegreesPT, -360, 360,
                 -(l.tilt_max_deg - l.tilt_min_deg), l.tilt_max_deg - l.tilt_min_deg) +
         Space1D("RelativeZoomTranslationSpace", kTransGenericZ, -1, 1) +
         Space2D("ContinuousPanTiltVelocitySpace", kVelGenericPT, -1, 1, -1, 1) +
         Space1D("ContinuousZoomVelocitySpace", kVelGenericZ, -1, 1) +
         Space1D("PanTiltSpeedSpace", kSpeedPT, 0, 1) + Space1D("ZoomSpeedSpace", kSpeedZ, 0, 1);
}

double Attr(const pugi::xml_node& n, const char* name, const std::string& where) {
  const pugi::xml_attribute a = n.attribute(name);
  char* end = nullptr;
  const double v = std::strtod(a.value(), &end);
  if (!a || end == a.value() || *end != '\0' || !std::isfinite(v)) {
    throw SoapFault("env:Sender", "ter:InvalidArgVal",
                    where + "/@" + name + ": expected a number, got '" + a.value() + "'");
  }
  return v;
}

void CheckRange(double v, double lo, double hi, const std::string& where) {
  if (v < lo - 1e-9 || v > hi + 1e-9) {
    throw SoapFault("env:Sender", "ter:InvalidPosition",
                    where + " = " + FormatNumber(v) + " is outside " + FormatNumber(lo) + ".." +
                        FormatNumber(hi));
  }
}

std::string SpaceOf(const pugi::xml_node& n, const std::string& fallback) {
  const pugi::xml_attribute a = n.attribute("space");
  return a ? std::string(a.value()) : fallback;
}

// Speed 0..1 from a PTZSpeed element (the larger axis; 1 when absent).
double SpeedOf(const pugi::xml_node& speed) {
  if (!speed) return 1.0;
  double s = 0.0;
  bool any = false;
  if (pugi::xml_node pt = ChildByLocal(speed, "PanTilt")) {
    s = std::max(
        {s, std::abs(Attr(pt, "x", "Speed/PanTilt")), std::abs(Attr(pt, "y", "Speed/PanTilt"))});
    any = true;
  }
  if (pugi::xml_node z = ChildByLocal(speed, "Zoom")) {
    s = std::max(s, std::abs(Attr(z, "x", "Speed/Zoom")));
    any = true;
  }
  return any ? std::clamp(s, 0.01, 1.0) : 1.0;
}

PtzPose AbsoluteTarget(const pugi::xml_node& position, const PtzPose& current, const PtzLimits& l) {
  PtzPose target = current;
  if (pugi::xml_node pt = ChildByLocal(position, "PanTilt")) {
    const double x = Attr(pt, "x", "Position/PanTilt"), y = Attr(pt, "y", "Position/PanTilt");
    const std::string space = SpaceOf(pt, kPosGenericPT);
    if (space == kPosGenericPT) {
      CheckRange(x, -1, 1, "Position/PanTilt/@x");
      CheckRange(y, -1, 1, "Position/PanTilt/@y");
      target.pan_deg = PanFromGenericX(x);
      target.tilt_deg = TiltFromGenericY(y, l);
    } else if (space == kPosDegreesPT) {
      CheckRange(x, l.pan_min_deg, l.pan_max_deg, "Position/PanTilt/@x");
      CheckRange(y, l.tilt_min_deg, l.tilt_max_deg, "Position/PanTilt/@y");
      target.pan_deg = x;
      target.tilt_deg = y;
    } else {
      throw SoapFault("env:Sender", "ter:InvalidArgVal",
                      "Position/PanTilt/@space: unsupported space '" + space + "'");
    }
  }
  if (pugi::xml_node z = ChildByLocal(position, "Zoom")) {
    const std::string space = SpaceOf(z, kPosGenericZ);
    if (space != kPosGenericZ) {
      throw SoapFault("env:Sender", "ter:InvalidArgVal",
                      "Position/Zoom/@space: unsupported space '" + space + "'");
    }
    target.zoom = Attr(z, "x", "Position/Zoom");
    CheckRange(target.zoom, 0, 1, "Position/Zoom/@x");
  }
  return target;
}

PtzPose RelativeTarget(const pugi::xml_node& translation, const PtzPose& current,
                       const PtzLimits& l) {
  PtzPose target = current;
  if (pugi::xml_node pt = ChildByLocal(translation, "PanTilt")) {
    const double x = Attr(pt, "x", "Translation/PanTilt"), y = Attr(pt, "y", "Translation/PanTilt");
    const std::string space = SpaceOf(pt, kTransGenericPT);
    if (space == kTransGenericPT) {
      target.pan_deg += 180.0 * x;
      target.tilt_deg += 0.5 * (l.tilt_max_deg - l.tilt_min_deg) * y;
    } else if (space == kTransDegreesPT) {
      target.pan_deg += x;
      target.tilt_deg += y;
    } else {
      throw SoapFault("env:Sender", "ter:InvalidArgVal",
                      "Translation/PanTilt/@space: unsupported space '" + space + "'");
    }
  }
  if (pugi::xml_node z = ChildByLocal(translation, "Zoom")) {
    target.zoom += Attr(z, "x", "Translation/Zoom");
  }
  return ClampToLimits(target, l);
}

std::string PresetsXml(const CameraContext& camera) {
  std::string out = "<tptz:GetPresetsResponse>";
  for (const PresetEntry& p : camera.presets->List()) {
    out += "<tptz:Preset token=\"" + XmlEscape(p.token) + "\"><tt:Name>" + XmlEscape(p.name) +
           "</tt:Name><tt:PTZPosition>" + PtzVectorXml(p.pose, camera.backend->limits()) +
           "</tt:PTZPosition></tptz:Preset>";
  }
  return out + "</tptz:GetPresetsResponse>";
}

}  // namespace

double GenericXFromPan(double pan_deg) { return pan_deg / 180.0; }
double PanFromGenericX(double x) { return 180.0 * x; }
double GenericYFromTilt(double tilt_deg, const PtzLimits& l) {
  return -1.0 + 2.0 * (tilt_deg - l.tilt_min_deg) / (l.tilt_max_deg - l.tilt_min_deg);
}
double TiltFromGenericY(double y, const PtzLimits& l) {
  return l.tilt_min_deg + 0.5 * (y + 1.0) * (l.tilt_max_deg - l.tilt_min_deg);
}

std::string PtzVectorXml(const PtzPose& pose, const PtzLimits& limits) {
  return "<tt:PanTilt x=\"" + FormatNumber(GenericXFromPan(pose.pan_deg)) + "\" y=\"" +
         FormatNumber(GenericYFromTilt(pose.tilt_deg, limits)) + "\" space=\"" + kPosGenericPT +
         "\"/><tt:Zoom x=\"" + FormatNumber(pose.zoom) + "\" space=\"" + kPosGenericZ + "\"/>";
}

std::string PtzConfigurationXml(const CameraContext& camera, const char* element) {
  (void)camera;
  return std::string("<") + element + " token=\"" + kPtzConfigToken +
         "\"><tt:Name>PTZ</tt:Name><tt:UseCount>1</tt:UseCount><tt:NodeToken>" + kPtzNodeToken +
         "</tt:NodeToken><tt:DefaultAbsolutePantTiltPositionSpace>" + kPosGenericPT +
         "</tt:DefaultAbsolutePantTiltPositionSpace><tt:DefaultAbsoluteZoomPositionSpace>" +
         kPosGenericZ +
         "</tt:DefaultAbsoluteZoomPositionSpace>"
         "<tt:DefaultRelativePanTiltTranslationSpace>" +
         kTransGenericPT +
         "</tt:DefaultRelativePanTiltTranslationSpace><tt:DefaultRelativeZoomTranslationSpace>" +
         kTransGenericZ +
         "</tt:DefaultRelativeZoomTranslationSpace><tt:DefaultContinuousPanTiltVelocitySpace>" +
         kVelGenericPT +
         "</tt:DefaultContinuousPanTiltVelocitySpace><tt:DefaultContinuousZoomVelocitySpace>" +
         kVelGenericZ +
         "</tt:DefaultContinuousZoomVelocitySpace><tt:DefaultPTZSpeed><tt:PanTilt x=\"1\" "
         "y=\"1\" space=\"" +
         kSpeedPT + "\"/><tt:Zoom x=\"1\" space=\"" + kSpeedZ +
         "\"/></tt:DefaultPTZSpeed><tt:DefaultPTZTimeout>PT10S</tt:DefaultPTZTimeout>"
         "<tt:PanTiltLimits><tt:Range><tt:URI>" +
         kPosGenericPT + "</tt:URI>" + Range("XRange", -1, 1) + Range("YRange", -1, 1) +
         "</tt:Range></tt:PanTiltLimits><tt:ZoomLimits><tt:Range><tt:URI>" + kPosGenericZ +
         "</tt:URI>" + Range("XRange", 0, 1) + "</tt:Range></tt:ZoomLimits></" + element + ">";
}

std::string HandlePtzOp(const CameraContext& camera, const SoapRequest& request) {
  const std::string& op = request.op_name;
  CameraBackend& head = *camera.backend;
  const PtzLimits limits = head.limits();
  const Clock::time_point now = camera.clock->Now();
  auto token_arg = [&](const char* name) {
    return std::string(ChildByLocal(request.op, name).text().get());
  };
  if (op == "GetNodes" || op == "GetNode") {
    if (op == "GetNode" && token_arg("NodeToken") != kPtzNodeToken) {
      throw SoapFault("env:Sender", "ter:NoEntity",
                      "GetNode: no PTZ node '" + token_arg("NodeToken") + "'");
    }
    const char* el = "tptz:PTZNode";  // the element name in both responses
    return "<tptz:" + op + "Response><" + el + " token=\"" + kPtzNodeToken +
           "\" FixedHomePosition=\"false\" GeoMove=\"false\"><tt:Name>PTZ head</tt:Name>"
           "<tt:SupportedPTZSpaces>" +
           SpacesXml(limits) + "</tt:SupportedPTZSpaces><tt:MaximumNumberOfPresets>" +
           std::to_string(PresetStore::kMaxPresets) +
           "</tt:MaximumNumberOfPresets><tt:HomeSupported>false</tt:HomeSupported></" + el +
           "></tptz:" + op + "Response>";
  }
  if (op == "GetConfigurations") {
    return "<tptz:GetConfigurationsResponse>" +
           PtzConfigurationXml(camera, "tptz:PTZConfiguration") +
           "</tptz:GetConfigurationsResponse>";
  }
  if (op == "GetConfiguration" || op == "GetConfigurationOptions") {
    const std::string token =
        token_arg(op == "GetConfiguration" ? "PTZConfigurationToken" : "ConfigurationToken");
    if (token != kPtzConfigToken) {
      throw SoapFault(
          "env:Sender", "ter:NoConfig",
          op + ": no PTZ configuration '" + token + "' (camsim serves '" + kPtzConfigToken + "')");
    }
    if (op == "GetConfiguration") {
      return "<tptz:GetConfigurationResponse>" +
             PtzConfigurationXml(camera, "tptz:PTZConfiguration") +
             "</tptz:GetConfigurationResponse>";
    }
    return "<tptz:GetConfigurationOptionsResponse><tptz:PTZConfigurationOptions><tt:Spaces>" +
           SpacesXml(limits) +
           "</tt:Spaces><tt:PTZTimeout><tt:Min>PT1S</tt:Min><tt:Max>PT60S</tt:Max>"
           "</tt:PTZTimeout></tptz:PTZConfigurationOptions>"
           "</tptz:GetConfigurationOptionsResponse>";
  }
  CheckProfileToken(request);
  if (op == "GetStatus") {
    const PtzState s = head.StateAt(now);
    const char* move = s.moving ? "MOVING" : "IDLE";
    return "<tptz:GetStatusResponse><tptz:PTZStatus><tt:Position>" +
           PtzVectorXml(s.reported, limits) + "</tt:Position><tt:MoveStatus><tt:PanTilt>" + move +
           "</tt:PanTilt><tt:Zoom>" + move + "</tt:Zoom></tt:MoveStatus><tt:UtcTime>" +
           FormatXsDateTime(camera.DeviceNow()) +
           "</tt:UtcTime></tptz:PTZStatus></tptz:GetStatusResponse>";
  }
  if (op == "AbsoluteMove") {
    const pugi::xml_node position = ChildByLocal(request.op, "Position");
    if (!position) {
      throw SoapFault("env:Sender", "ter:InvalidArgVal", "AbsoluteMove: Position is missing");
    }
    const PtzPose target = AbsoluteTarget(position, head.StateAt(now).reported, limits);
    head.MoveTo(target, SpeedOf(ChildByLocal(request.op, "Speed")), now);
    return "<tptz:AbsoluteMoveResponse/>";
  }
  if (op == "RelativeMove") {
    const pugi::xml_node translation = ChildByLocal(request.op, "Translation");
    if (!translation) {
      throw SoapFault("env:Sender", "ter:InvalidArgVal", "RelativeMove: Translation is missing");
    }
    const PtzPose target = RelativeTarget(translation, head.StateAt(now).reported, limits);
    head.MoveTo(target, SpeedOf(ChildByLocal(request.op, "Speed")), now);
    return "<tptz:RelativeMoveResponse/>";
  }
  if (op == "ContinuousMove") {
    const pugi::xml_node velocity = ChildByLocal(request.op, "Velocity");
    if (!velocity) {
      throw SoapFault("env:Sender", "ter:InvalidArgVal", "ContinuousMove: Velocity is missing");
    }
    // Run towards the limits at |v| of full speed; Stop (or a new command) ends it.
    PtzPose target = head.StateAt(now).reported;
    double speed = 0.0;
    if (pugi::xml_node pt = ChildByLocal(velocity, "PanTilt")) {
      const double vx = Attr(pt, "x", "Velocity/PanTilt"), vy = Attr(pt, "y", "Velocity/PanTilt");
      if (vx != 0) target.pan_deg = vx > 0 ? limits.pan_max_deg : limits.pan_min_deg;
      if (vy != 0) target.tilt_deg = vy > 0 ? limits.tilt_max_deg : limits.tilt_min_deg;
      speed = std::max({speed, std::abs(vx), std::abs(vy)});
    }
    if (pugi::xml_node z = ChildByLocal(velocity, "Zoom")) {
      const double vz = Attr(z, "x", "Velocity/Zoom");
      if (vz != 0) target.zoom = vz > 0 ? 1.0 : 0.0;
      speed = std::max(speed, std::abs(vz));
    }
    if (speed > 0) {
      head.MoveTo(target, std::min(speed, 1.0), now);
    } else {
      head.Stop(now);
    }
    return "<tptz:ContinuousMoveResponse/>";
  }
  if (op == "Stop") {
    head.Stop(now);
    return "<tptz:StopResponse/>";
  }
  if (op == "GetPresets") return PresetsXml(camera);
  if (op == "SetPreset") {
    const std::string token = camera.presets->Set(token_arg("PresetToken"), token_arg("PresetName"),
                                                  head.StateAt(now).reported);
    if (token.empty()) {
      throw SoapFault("env:Receiver", "ter:TooManyPresets", "SetPreset: all presets are in use");
    }
    return "<tptz:SetPresetResponse><tptz:PresetToken>" + XmlEscape(token) +
           "</tptz:PresetToken></tptz:SetPresetResponse>";
  }
  if (op == "GotoPreset" || op == "RemovePreset") {
    const std::string token = token_arg("PresetToken");
    const auto preset = camera.presets->Find(token);
    if (!preset) {
      throw SoapFault("env:Sender", "ter:NoToken", op + ": no preset with token '" + token + "'");
    }
    if (op == "RemovePreset") {
      camera.presets->Remove(token);
      return "<tptz:RemovePresetResponse/>";
    }
    head.MoveTo(preset->pose, SpeedOf(ChildByLocal(request.op, "Speed")), now);
    return "<tptz:GotoPresetResponse/>";
  }
  throw SoapFault("env:Receiver", "ter:ActionNotSupported",
                  "PTZ service: operation " + op + " is not supported by camsim");
}

std::string HandleOnvifOp(const CameraContext& camera, const SoapRequest& request) {
  if (request.op_ns == kNsDevice) return HandleDeviceOp(camera, request);
  if (request.op_ns == kNsMedia) return HandleMediaOp(camera, request);
  if (request.op_ns == kNsPtz) return HandlePtzOp(camera, request);
  throw SoapFault("env:Receiver", "ter:ActionNotSupported",
                  "operation {" + request.op_ns + "}" + request.op_name +
                      " belongs to no service camsim serves");
}

bool IsUnauthenticatedOp(const SoapRequest& request) {
  return request.op_ns == kNsDevice && request.op_name == "GetSystemDateAndTime";
}

}  // namespace icewatch::camsim
