// Per-camera injected faults, switchable at runtime (control endpoint) or from a file.
// JSON shape, per camera (every field optional; unknown fields are errors):
//   {"http_500": bool, "timeout": bool, "slow_bytes_per_s": number (0 = off),
//    "malformed_xml": bool, "namespace": "" | "renamed" | "undeclared", "auth_fail": bool,
//    "clock_skew_s": number, "never_reach": bool, "rtsp_stall": bool, "rtsp_frozen": bool,
//    "rtsp_drop": true (action: close RTSP sessions now), "reboot": true (action), "reboot_s": n}
// A faults file maps camera id -> that object.
#pragma once

#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

namespace icewatch::camsim {

struct CameraFaults {
  bool http_500 = false;          // every HTTP/SOAP/ISAPI request answers 500
  bool timeout = false;           // accept, read the request, never reply (until switched off)
  double slow_bytes_per_s = 0.0;  // dribble replies at this rate
  bool malformed_xml = false;     // XML replies cut in half
  std::string ns_mode;            // "renamed": legal unusual prefixes; "undeclared": broken
  bool auth_fail = false;         // reject every credential
  double clock_skew_s = 0.0;      // added to the device clock
  bool never_reach = false;       // PTZ head stops short, stays MOVING
  bool rtsp_stall = false;        // stop pushing frames
  bool rtsp_frozen = false;       // repeat the last frame
};

// One-shot actions carried by a faults update.
struct FaultActions {
  bool rtsp_drop = false;
  bool reboot = false;
  double reboot_s = 3.0;
};

// Applies the fields present in update to faults; throws std::invalid_argument naming
// where (context + field) and what was wrong.
void ApplyFaultsJson(const nlohmann::json& update, const std::string& context, CameraFaults* faults,
                     FaultActions* actions);
nlohmann::json FaultsToJson(const CameraFaults& faults);

class FaultState {
 public:
  CameraFaults Get() const {
    std::lock_guard lock(mutex_);
    return faults_;
  }
  void Set(const CameraFaults& faults) {
    std::lock_guard lock(mutex_);
    faults_ = faults;
  }

 private:
  mutable std::mutex mutex_;
  CameraFaults faults_;
};

}  // namespace icewatch::camsim
