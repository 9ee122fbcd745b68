#include "tools/camsim/faults.h"

#include <cmath>
#include <stdexcept>

namespace icewatch::camsim {
namespace {

bool GetBool(const nlohmann::json& v, const std::string& where) {
  if (!v.is_boolean())
    throw std::invalid_argument(where + ": expected true/false, got " + v.dump());
  return v.get<bool>();
}

double GetNumber(const nlohmann::json& v, const std::string& where, double min, double max) {
  if (!v.is_number()) throw std::invalid_argument(where + ": expected a number, got " + v.dump());
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < min || x > max) {
    throw std::invalid_argument(where + ": " + v.dump() + " is outside " + std::to_string(min) +
                                ".." + std::to_string(max));
  }
  return x;
}

}  // namespace

void ApplyFaultsJson(const nlohmann::json& update, const std::string& context, CameraFaults* faults,
                     FaultActions* actions) {
  if (!update.is_object()) {
    throw std::invalid_argument(context + ": expected an object of faults, got " + update.dump());
  }
  CameraFaults f = *faults;
  FaultActions a;
  for (const auto& [key, value] : update.items()) {
    std::string where = context;
    where += ".";
    where += key;
    if (key == "http_500") {
      f.http_500 = GetBool(value, where);
    } else if (key == "timeout") {
      f.timeout = GetBool(value, where);
    } else if (key == "slow_bytes_per_s") {
      f.slow_bytes_per_s = GetNumber(value, where, 0.0, 1e9);
    } else if (key == "malformed_xml") {
      f.malformed_xml = GetBool(value, where);
    } else if (key == "namespace") {
      if (!value.is_string() || (value != "" && value != "renamed" && value != "undeclared")) {
        throw std::invalid_argument(where + ": expected \"\", \"renamed\" or \"undeclared\", got " +
                                    value.dump());
      }
      f.ns_mode = value.get<std::string>();
    } else if (key == "auth_fail") {
      f.auth_fail = GetBool(value, where);
    } else if (key == "clock_skew_s") {
      f.clock_skew_s = GetNumber(value, where, -1e9, 1e9);
    } else if (key == "never_reach") {
      f.never_reach = GetBool(value, where);
    } else if (key == "rtsp_stall") {
      f.rtsp_stall = GetBool(value, where);
    } else if (key == "rtsp_frozen") {
      f.rtsp_frozen = GetBool(value, where);
    } else if (key == "rtsp_drop") {
      a.rtsp_drop = GetBool(value, where);
    } else if (key == "reboot") {
      a.reboot = GetBool(value, where);
    } else if (key == "reboot_s") {
      a.reboot_s = GetNumber(value, where, 0.0, 600.0);
    } else {
      throw std::invalid_argument(where + ": unknown fault");
    }
  }
  *faults = f;
  if (actions) *actions = a;
}

nlohmann::json FaultsToJson(const CameraFaults& f) {
  return {{"http_500", f.http_500},
          {"timeout", f.timeout},
          {"slow_bytes_per_s", f.slow_bytes_per_s},
          {"malformed_xml", f.malformed_xml},
          {"namespace", f.ns_mode},
          {"auth_fail", f.auth_fail},
          {"clock_skew_s", f.clock_skew_s},
          {"never_reach", f.never_reach},
          {"rtsp_stall", f.rtsp_stall},
          {"rtsp_frozen", f.rtsp_frozen}};
}

}  // namespace icewatch::camsim
