#include "drivers/onvif/onvif_parse.h"

#include <cstdio>
#include <ctime>

namespace icewatch::drivers::onvif {

using xml::Attr;
using xml::Child;
using xml::ChildText;
using xml::Descendant;
using xml::ParseError;
using xml::Text;

namespace {

// Loads the envelope and returns the first element inside Body.
pugi::xml_node BodyContent(std::string_view body, pugi::xml_document* doc, std::string_view what) {
  xml::Load(body, doc, what);
  pugi::xml_node envelope = doc->document_element();
  if (!xml::Is(envelope, "Envelope")) {
    throw ParseError(std::string(what) + ": root element is '" + envelope.name() +
                     "', not a SOAP Envelope");
  }
  pugi::xml_node soap_body = Child(envelope, "Body");
  if (!soap_body) throw ParseError(std::string(what) + ": SOAP Envelope has no Body");
  for (pugi::xml_node c = soap_body.first_child(); c; c = c.next_sibling()) {
    if (c.type() == pugi::node_element) return c;
  }
  throw ParseError(std::string(what) + ": SOAP Body is empty");
}

pugi::xml_node Expect(std::string_view body, pugi::xml_document* doc, std::string_view response) {
  pugi::xml_node content = BodyContent(body, doc, response);
  if (!xml::Is(content, response)) {
    throw ParseError(std::string(response) + ": expected element " + std::string(response) +
                     " in the SOAP Body, got '" + content.name() + "'");
  }
  return content;
}

Range ParseRange(const pugi::xml_node& node, std::string_view what) {
  Range r;
  r.min = xml::RequireNumber(Child(node, "Min"), std::string(what) + "/Min");
  r.max = xml::RequireNumber(Child(node, "Max"), std::string(what) + "/Max");
  return r;
}

PtzSpaces ParseSpaces(const pugi::xml_node& spaces) {
  PtzSpaces out;
  for (pugi::xml_node c = spaces.first_child(); c; c = c.next_sibling()) {
    if (xml::Is(c, "AbsolutePanTiltPositionSpace")) {
      Space s;
      s.uri = ChildText(c, "URI");
      s.x = ParseRange(Child(c, "XRange"), "AbsolutePanTiltPositionSpace/XRange");
      s.y = ParseRange(Child(c, "YRange"), "AbsolutePanTiltPositionSpace/YRange");
      out.absolute_pan_tilt.push_back(s);
    } else if (xml::Is(c, "AbsoluteZoomPositionSpace")) {
      Space s;
      s.uri = ChildText(c, "URI");
      s.x = ParseRange(Child(c, "XRange"), "AbsoluteZoomPositionSpace/XRange");
      out.absolute_zoom.push_back(s);
    }
  }
  return out;
}

void ParsePosition(const pugi::xml_node& position, OnvifPtzStatus* status, std::string_view what) {
  if (pugi::xml_node pt = Child(position, "PanTilt")) {
    status->pan = xml::ToNumber(Attr(pt, "x"));
    status->tilt = xml::ToNumber(Attr(pt, "y"));
    if (!status->pan || !status->tilt) {
      throw ParseError(std::string(what) + "/PanTilt: x='" + Attr(pt, "x") + "' y='" +
                       Attr(pt, "y") + "' are not numbers");
    }
    status->pan_tilt_space = Attr(pt, "space");
  }
  if (pugi::xml_node z = Child(position, "Zoom")) {  // often missing on fixed-lens heads
    status->zoom = xml::ToNumber(Attr(z, "x"));
    if (!status->zoom) {
      throw ParseError(std::string(what) + "/Zoom: x='" + Attr(z, "x") + "' is not a number");
    }
    status->zoom_space = Attr(z, "space");
  }
}

}  // namespace

bool SoapFault::IsAuth() const {
  for (const std::string* s : {&subcode, &code, &reason}) {
    for (const char* key : {"NotAuthorized", "FailedAuthentication", "InvalidSecurity",
                            "Unauthorized", "SecurityTokenUnavailable"}) {
      if (s->find(key) != std::string::npos) return true;
    }
  }
  return false;
}

std::optional<SoapFault> ParseSoapFault(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node content = BodyContent(body, &doc, "SOAP reply");
  if (!xml::Is(content, "Fault")) return std::nullopt;
  SoapFault fault;
  if (pugi::xml_node code = Child(content, "Code")) {  // SOAP 1.2
    fault.code = ChildText(code, "Value");
    for (pugi::xml_node sub = Child(code, "Subcode"); sub; sub = Child(sub, "Subcode")) {
      fault.subcode = ChildText(sub, "Value");
    }
    pugi::xml_node reason = Child(content, "Reason");
    fault.reason = ChildText(reason, "Text");
  } else {  // SOAP 1.1
    fault.code = ChildText(content, "faultcode");
    fault.reason = ChildText(content, "faultstring");
  }
  if (fault.code.empty()) fault.code = "(no code)";
  return fault;
}

std::optional<Clock::time_point> ParseIsoUtc(std::string_view text) {
  const std::string s(text);
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double sec = 0.0;
  char tail[16] = {0};
  const int n =
      std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%15s", &y, &mo, &d, &h, &mi, &sec, tail);
  if (n < 6) return std::nullopt;
  const std::string zone(tail);
  if (!(zone.empty() || zone == "Z" || zone == "+00:00" || zone == "+0000")) return std::nullopt;
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || !(sec >= 0.0 && sec < 61.0)) {
    return std::nullopt;
  }
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  tm.tm_sec = 0;
  const std::time_t t = timegm(&tm);
  return Clock::from_time_t(t) +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(sec));
}

Clock::time_point ParseSystemDateAndTime(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetSystemDateAndTimeResponse");
  pugi::xml_node utc = Descendant(r, "UTCDateTime");
  if (!utc) throw ParseError("GetSystemDateAndTimeResponse: no UTCDateTime");
  pugi::xml_node date = Child(utc, "Date");
  pugi::xml_node time = Child(utc, "Time");
  std::tm tm{};
  tm.tm_year =
      static_cast<int>(xml::RequireNumber(Child(date, "Year"), "UTCDateTime/Date/Year")) - 1900;
  tm.tm_mon =
      static_cast<int>(xml::RequireNumber(Child(date, "Month"), "UTCDateTime/Date/Month")) - 1;
  tm.tm_mday = static_cast<int>(xml::RequireNumber(Child(date, "Day"), "UTCDateTime/Date/Day"));
  tm.tm_hour = static_cast<int>(xml::RequireNumber(Child(time, "Hour"), "UTCDateTime/Time/Hour"));
  tm.tm_min =
      static_cast<int>(xml::RequireNumber(Child(time, "Minute"), "UTCDateTime/Time/Minute"));
  tm.tm_sec =
      static_cast<int>(xml::RequireNumber(Child(time, "Second"), "UTCDateTime/Time/Second"));
  if (tm.tm_year < 70 || tm.tm_year > 300 || tm.tm_mon < 0 || tm.tm_mon > 11 || tm.tm_mday < 1 ||
      tm.tm_mday > 31 || tm.tm_hour < 0 || tm.tm_hour > 23 || tm.tm_min < 0 || tm.tm_min > 59 ||
      tm.tm_sec < 0 || tm.tm_sec > 60) {
    throw ParseError("GetSystemDateAndTimeResponse: UTCDateTime out of range");
  }
  return Clock::from_time_t(timegm(&tm));
}

DeviceInformation ParseDeviceInformation(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetDeviceInformationResponse");
  return {ChildText(r, "Manufacturer"), ChildText(r, "Model"), ChildText(r, "FirmwareVersion"),
          ChildText(r, "SerialNumber"), ChildText(r, "HardwareId")};
}

std::map<std::string, std::string> ParseServices(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetServicesResponse");
  std::map<std::string, std::string> out;
  for (pugi::xml_node s = r.first_child(); s; s = s.next_sibling()) {
    if (!xml::Is(s, "Service")) continue;
    const std::string ns = ChildText(s, "Namespace");
    const std::string xaddr = ChildText(s, "XAddr");
    if (!ns.empty() && !xaddr.empty()) out[ns] = xaddr;
  }
  if (out.empty()) throw ParseError("GetServicesResponse: no Service with Namespace and XAddr");
  return out;
}

std::map<std::string, std::string> ParseCapabilities(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetCapabilitiesResponse");
  pugi::xml_node caps = Child(r, "Capabilities");
  std::map<std::string, std::string> out;
  const std::pair<const char*, const char*> kinds[] = {
      {"Device", kNsDevice}, {"Media", kNsMedia}, {"PTZ", kNsPtz}};
  for (const auto& [element, ns] : kinds) {
    const std::string xaddr = ChildText(Child(caps, element), "XAddr");
    if (!xaddr.empty()) out[ns] = xaddr;
  }
  if (out.empty()) throw ParseError("GetCapabilitiesResponse: no Device/Media/PTZ XAddr");
  return out;
}

std::vector<MediaProfile> ParseProfiles(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetProfilesResponse");
  std::vector<MediaProfile> out;
  for (pugi::xml_node p = r.first_child(); p; p = p.next_sibling()) {
    if (!xml::Is(p, "Profiles")) continue;
    MediaProfile profile;
    profile.token = Attr(p, "token");
    if (profile.token.empty()) throw ParseError("GetProfilesResponse/Profiles: no token attribute");
    profile.name = ChildText(p, "Name");
    if (pugi::xml_node ptz = Child(p, "PTZConfiguration")) {
      profile.ptz_configuration_token = Attr(ptz, "token");
      profile.ptz_node_token = ChildText(ptz, "NodeToken");
      profile.default_pan_tilt_space = ChildText(ptz, "DefaultAbsolutePantTiltPositionSpace");
      profile.default_zoom_space = ChildText(ptz, "DefaultAbsoluteZoomPositionSpace");
    }
    if (pugi::xml_node venc = Child(p, "VideoEncoderConfiguration")) {
      profile.encoding = ChildText(venc, "Encoding");
      pugi::xml_node res = Child(venc, "Resolution");
      profile.width = static_cast<int>(xml::ToNumber(ChildText(res, "Width")).value_or(0));
      profile.height = static_cast<int>(xml::ToNumber(ChildText(res, "Height")).value_or(0));
    }
    out.push_back(profile);
  }
  if (out.empty()) throw ParseError("GetProfilesResponse: no Profiles");
  return out;
}

std::string ParseMediaUri(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = BodyContent(body, &doc, "GetStreamUri/GetSnapshotUri reply");
  const std::string uri = ChildText(Child(r, "MediaUri"), "Uri");
  if (uri.empty()) {
    throw ParseError(std::string(r.name()) + ": no MediaUri/Uri");
  }
  return uri;
}

std::vector<PtzNode> ParseNodes(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetNodesResponse");
  std::vector<PtzNode> out;
  for (pugi::xml_node n = r.first_child(); n; n = n.next_sibling()) {
    if (!xml::Is(n, "PTZNode")) continue;
    PtzNode node;
    node.token = Attr(n, "token");
    node.name = ChildText(n, "Name");
    node.spaces = ParseSpaces(Child(n, "SupportedPTZSpaces"));
    node.max_presets =
        static_cast<int>(xml::ToNumber(ChildText(n, "MaximumNumberOfPresets")).value_or(0));
    out.push_back(node);
  }
  if (out.empty()) throw ParseError("GetNodesResponse: no PTZNode");
  return out;
}

PtzSpaces ParseConfigurationOptions(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetConfigurationOptionsResponse");
  pugi::xml_node spaces = Child(Child(r, "PTZConfigurationOptions"), "Spaces");
  if (!spaces)
    throw ParseError("GetConfigurationOptionsResponse: no PTZConfigurationOptions/Spaces");
  return ParseSpaces(spaces);
}

OnvifPtzStatus ParsePtzStatus(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetStatusResponse");
  pugi::xml_node status = Child(r, "PTZStatus");
  if (!status) throw ParseError("GetStatusResponse: no PTZStatus");
  OnvifPtzStatus out;
  if (pugi::xml_node pos = Child(status, "Position"))
    ParsePosition(pos, &out, "PTZStatus/Position");
  if (pugi::xml_node move = Child(status, "MoveStatus")) {
    out.move_pan_tilt = ChildText(move, "PanTilt");
    out.move_zoom = ChildText(move, "Zoom");
  }
  const std::string utc = ChildText(status, "UtcTime");
  if (!utc.empty()) out.utc_time = ParseIsoUtc(utc);
  return out;
}

std::vector<OnvifPreset> ParsePresets(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "GetPresetsResponse");
  std::vector<OnvifPreset> out;
  for (pugi::xml_node p = r.first_child(); p; p = p.next_sibling()) {
    if (!xml::Is(p, "Preset")) continue;
    OnvifPreset preset;
    preset.token = Attr(p, "token");
    preset.name = ChildText(p, "Name");
    if (pugi::xml_node pos = Child(p, "PTZPosition")) {
      ParsePosition(pos, &preset.position, "Preset/PTZPosition");
    }
    out.push_back(preset);
  }
  return out;
}

std::string ParseSetPresetToken(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node r = Expect(body, &doc, "SetPresetResponse");
  const std::string token = ChildText(r, "PresetToken");
  if (token.empty()) throw ParseError("SetPresetResponse: no PresetToken");
  return token;
}

}  // namespace icewatch::drivers::onvif
