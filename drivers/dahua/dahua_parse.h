// Pure parsers for Dahua HTTP API (CGI) replies: "key=value" lines. Fuzzed in fuzz/.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/onvif/xml_util.h"  // xml::ParseError, the common parse error type

namespace icewatch::drivers::dahua {

// "a.b[0]=x\r\n..." -> {"a.b[0]": "x"}. Throws xml::ParseError on a line without '='.
std::map<std::string, std::string> ParseKeyValues(std::string_view body);

struct DahuaStatus {
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
  std::optional<double> zoom;  // the zoom value as reported (a multiple on most firmware)
  std::string move_status;     // "Idle", "Moving" or empty
};

// ptz.cgi?action=getStatus. Accepts the documented misspelling "Postion" and "Position".
DahuaStatus ParseDahuaStatus(std::string_view body);

struct DahuaPreset {
  std::string index;
  std::string name;
};
// ptz.cgi?action=getPresets: presets[i].Index / presets[i].Name.
std::vector<DahuaPreset> ParseDahuaPresets(std::string_view body);

// A control reply: true for "OK"; throws xml::ParseError with the reason for "Error ...".
void ParseDahuaOk(std::string_view body);

}  // namespace icewatch::drivers::dahua
