// Pure parsers for Hikvision ISAPI PTZ replies (XML, namespace-agnostic). Fuzzed in fuzz/.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/onvif/xml_util.h"

namespace icewatch::drivers::hikvision {

// PTZStatus/AbsoluteHigh, converted from tenths: azimuth and elevation in degrees, zoom ratio
// (absoluteZoom / 10, so 1.0 = widest).
struct IsapiPosition {
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
  std::optional<double> zoom_ratio;
};

struct IsapiPreset {
  std::string id;
  std::string name;
};

struct IsapiResponseStatus {
  int status_code = 0;  // 1 = OK
  std::string status_string;
  std::string sub_status_code;
};

IsapiPosition ParseIsapiStatus(std::string_view body);
std::vector<IsapiPreset> ParseIsapiPresets(std::string_view body);
// A <ResponseStatus> reply (errors and PUT results); nullopt if the body is not one.
std::optional<IsapiResponseStatus> ParseIsapiResponseStatus(std::string_view body);

// Request bodies.
std::string BuildIsapiAbsolute(const IsapiPosition& position);
std::string BuildIsapiPreset(const std::string& id, const std::string& name);

}  // namespace icewatch::drivers::hikvision
