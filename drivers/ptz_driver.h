// The one interface every PTZ camera driver implements (ONVIF, Hikvision, Dahua, sim).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace icewatch::drivers {

using Clock = std::chrono::system_clock;

enum class MoveStatus { kIdle, kMoving, kUnknown };
const char* ToString(MoveStatus status);

// A pan/tilt/zoom position in the camera's own reported frame: degrees (pan clockwise
// positive, tilt positive looking down) and zoom normalised to 0..1 as ONVIF reports it.
struct PtzPosition {
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
  double zoom = 0.0;
};

struct PtzStatus {
  PtzPosition position;
  MoveStatus move_status = MoveStatus::kUnknown;
  std::optional<Clock::time_point> device_time;  // the camera's clock, where it says
  Clock::time_point received_at;                 // our clock when the reply arrived
};

struct Preset {
  std::string token;
  std::string name;
  std::optional<PtzPosition> position;
};

// What a driver can do; callers branch on these flags, never on the driver's name.
struct Capabilities {
  bool absolute_move = false;
  bool relative_move = false;
  bool continuous_move = false;
  bool presets = false;
  bool move_status = false;        // the camera reports MOVING/IDLE
  bool position_readback = false;  // the camera reports its position
  bool device_time = false;        // status carries the device clock
  bool snapshot = false;
  bool stream = false;
};

enum class ErrorKind {
  kUnreachable,    // connection refused, DNS, no route
  kTimeout,        // connect or read timeout
  kAuth,           // 401, NotAuthorized fault, stale WS-Security timestamp
  kFault,          // the device answered with a fault (code and reason carried)
  kUnsupported,    // the device or driver cannot do this operation
  kMalformedReply  // the reply could not be understood
};
const char* ToString(ErrorKind kind);

// Every driver failure: typed, and naming the camera and the operation.
class DriverError : public std::runtime_error {
 public:
  DriverError(ErrorKind kind, std::string camera_id, std::string operation, std::string detail,
              std::string fault_code = {});
  ErrorKind kind() const { return kind_; }
  const std::string& camera_id() const { return camera_id_; }
  const std::string& operation() const { return operation_; }
  const std::string& detail() const { return detail_; }
  const std::string& fault_code() const { return fault_code_; }

 private:
  ErrorKind kind_;
  std::string camera_id_;
  std::string operation_;
  std::string detail_;
  std::string fault_code_;
};

class PtzDriver {
 public:
  virtual ~PtzDriver() = default;

  virtual const std::string& camera_id() const = 0;
  virtual Capabilities capabilities() const = 0;

  // Opens the session (service discovery, clock offset, profile choice). Idempotent.
  virtual void Connect() = 0;
  virtual PtzStatus GetStatus() = 0;
  // speed is 0..1 of the camera's maximum; 1 = fastest.
  virtual void AbsoluteMove(const PtzPosition& target, double speed) = 0;
  virtual void Stop() = 0;
  virtual std::vector<Preset> GetPresets() = 0;
  virtual void GotoPreset(const std::string& token, double speed) = 0;
  // Stores the current position under name; returns the preset token.
  virtual std::string SetPreset(const std::string& name) = 0;

  // Where the frames come from; empty if the camera offers none.
  virtual std::string StreamUri() { return {}; }
  virtual std::string SnapshotUri() { return {}; }
};

}  // namespace icewatch::drivers
