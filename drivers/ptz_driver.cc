#include "drivers/ptz_driver.h"

#include <utility>

namespace icewatch::drivers {

const char* ToString(MoveStatus status) {
  switch (status) {
    case MoveStatus::kIdle:
      return "idle";
    case MoveStatus::kMoving:
      return "moving";
    case MoveStatus::kUnknown:
      return "unknown";
  }
  return "unknown";
}

const char* ToString(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kUnreachable:
      return "unreachable";
    case ErrorKind::kTimeout:
      return "timeout";
    case ErrorKind::kAuth:
      return "auth";
    case ErrorKind::kFault:
      return "fault";
    case ErrorKind::kUnsupported:
      return "unsupported";
    case ErrorKind::kMalformedReply:
      return "malformed_reply";
  }
  return "unknown";
}

namespace {
std::string Compose(ErrorKind kind, const std::string& camera_id, const std::string& operation,
                    const std::string& detail, const std::string& fault_code) {
  std::string message = camera_id + ": " + operation + ": " + ToString(kind) + ": " + detail;
  if (!fault_code.empty()) message += " (fault " + fault_code + ")";
  return message;
}
}  // namespace

DriverError::DriverError(ErrorKind kind, std::string camera_id, std::string operation,
                         std::string detail, std::string fault_code)
    : std::runtime_error(Compose(kind, camera_id, operation, detail, fault_code)),
      kind_(kind),
      camera_id_(std::move(camera_id)),
      operation_(std::move(operation)),
      detail_(std::move(detail)),
      fault_code_(std::move(fault_code)) {}

}  // namespace icewatch::drivers
