// The REST API's one error table: every failure a client can see has a code, a slug, a message
// and an HTTP status here, and is rendered at one catch boundary (rest_server.cc).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace icewatch::daemon {

enum class ErrorCode {
  kBadParameter,
  kUnauthorized,
  kForbidden,
  kNotFound,
  kNoMeasurement,
  kMeasurementNotFound,
  kObservationNotFound,
  kOverlayGone,
  kUnknownPatrol,
  kPatrolBusy,
  kWritesDisabled,
  kStorageFull,
  kStorageError,
  kShuttingDown,
  kInternal,
};

struct ErrorInfo {
  ErrorCode code;
  int number;         // stable numeric code
  const char* slug;   // stable machine-readable name
  const char* message;
  int http_status;
};

const std::vector<ErrorInfo>& ErrorTable();
const ErrorInfo& Info(ErrorCode code);

// Thrown anywhere below the REST layer; detail names the parameter/value involved.
class ApiError : public std::runtime_error {
 public:
  ApiError(ErrorCode code, std::string detail);
  ErrorCode code() const { return code_; }
  const std::string& detail() const { return detail_; }

 private:
  ErrorCode code_;
  std::string detail_;
};

// {"error": {"code": 1001, "slug": "bad_parameter", "message": "...", "detail": "..."}}
nlohmann::json ErrorBody(ErrorCode code, const std::string& detail);

}  // namespace icewatch::daemon
