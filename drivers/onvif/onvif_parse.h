// Pure parsers for ONVIF SOAP replies (SOAP 1.1 or 1.2, any prefixes). Each takes the whole
// HTTP body and throws xml::ParseError naming what was missing; fuzzed in fuzz/.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/onvif/xml_util.h"
#include "drivers/ptz_driver.h"

namespace icewatch::drivers::onvif {

inline constexpr const char* kNsDevice = "http://www.onvif.org/ver10/device/wsdl";
inline constexpr const char* kNsMedia = "http://www.onvif.org/ver10/media/wsdl";
inline constexpr const char* kNsPtz = "http://www.onvif.org/ver20/ptz/wsdl";
inline constexpr const char* kNsSchema = "http://www.onvif.org/ver10/schema";
inline constexpr const char* kGenericPanTiltSpace =
    "http://www.onvif.org/ver10/tptz/PanTiltSpaces/PositionGenericSpace";
inline constexpr const char* kGenericZoomSpace =
    "http://www.onvif.org/ver10/tptz/ZoomSpaces/PositionGenericSpace";

struct SoapFault {
  std::string code;     // e.g. "env:Sender" (SOAP 1.2 Code/Value or 1.1 faultcode)
  std::string subcode;  // innermost Subcode/Value, e.g. "ter:NotAuthorized"
  std::string reason;
  bool IsAuth() const;  // NotAuthorized, FailedAuthentication, InvalidSecurity...
};

// The fault in a SOAP envelope, if the Body holds one. Throws ParseError if not a SOAP envelope.
std::optional<SoapFault> ParseSoapFault(std::string_view body);

struct DeviceInformation {
  std::string manufacturer, model, firmware_version, serial_number, hardware_id;
};

struct Range {
  double min = 0.0;
  double max = 0.0;
};

struct Space {
  std::string uri;
  Range x;
  Range y;  // unused for zoom spaces
};

struct PtzSpaces {
  std::vector<Space> absolute_pan_tilt;
  std::vector<Space> absolute_zoom;
};

struct PtzNode {
  std::string token;
  std::string name;
  PtzSpaces spaces;
  int max_presets = 0;
};

struct MediaProfile {
  std::string token;
  std::string name;
  std::string ptz_configuration_token;  // empty: the profile has no PTZ
  std::string ptz_node_token;
  std::string default_pan_tilt_space;
  std::string default_zoom_space;
  std::string encoding;
  int width = 0;
  int height = 0;
};

struct OnvifPtzStatus {
  std::optional<double> pan, tilt, zoom;   // in the reported spaces
  std::string pan_tilt_space, zoom_space;  // attribute values, may be empty
  std::string move_pan_tilt, move_zoom;    // "IDLE", "MOVING", "UNKNOWN" or empty
  std::optional<Clock::time_point> utc_time;
};

struct OnvifPreset {
  std::string token;
  std::string name;
  OnvifPtzStatus position;  // only pan/tilt/zoom fields filled, if reported
};

// ISO 8601 UTC ("2026-12-13T18:22:07Z", fractional seconds and +00:00 accepted).
std::optional<Clock::time_point> ParseIsoUtc(std::string_view text);

Clock::time_point ParseSystemDateAndTime(std::string_view body);
DeviceInformation ParseDeviceInformation(std::string_view body);
// Service namespace -> XAddr.
std::map<std::string, std::string> ParseServices(std::string_view body);
std::map<std::string, std::string> ParseCapabilities(std::string_view body);
std::vector<MediaProfile> ParseProfiles(std::string_view body);
std::string ParseMediaUri(std::string_view body);  // GetStreamUri / GetSnapshotUri
std::vector<PtzNode> ParseNodes(std::string_view body);
PtzSpaces ParseConfigurationOptions(std::string_view body);
OnvifPtzStatus ParsePtzStatus(std::string_view body);
std::vector<OnvifPreset> ParsePresets(std::string_view body);
std::string ParseSetPresetToken(std::string_view body);

}  // namespace icewatch::drivers::onvif
