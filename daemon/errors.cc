#include "daemon/errors.h"

namespace icewatch::daemon {

const std::vector<ErrorInfo>& ErrorTable() {
  static const std::vector<ErrorInfo> table = {
      {ErrorCode::kBadParameter, 1001, "bad_parameter", "a request parameter is invalid", 400},
      {ErrorCode::kUnauthorized, 1002, "unauthorized", "a bearer token is required", 401},
      {ErrorCode::kForbidden, 1003, "forbidden", "the bearer token is not valid", 403},
      {ErrorCode::kNotFound, 1004, "not_found", "no such endpoint", 404},
      {ErrorCode::kNoMeasurement, 1005, "no_measurement", "no measurement has been stored yet", 404},
      {ErrorCode::kMeasurementNotFound, 1006, "measurement_not_found", "no measurement with this id", 404},
      {ErrorCode::kObservationNotFound, 1007, "observation_not_found", "no observation with this id", 404},
      {ErrorCode::kOverlayGone, 1008, "overlay_gone", "the overlay image was removed by retention or never written", 410},
      {ErrorCode::kUnknownPatrol, 1009, "unknown_patrol", "no patrol with this name", 404},
      {ErrorCode::kPatrolBusy, 1010, "patrol_busy", "a patrol is already running", 409},
      {ErrorCode::kWritesDisabled, 1011, "writes_disabled", "write endpoints are disabled (no api.token_file)", 403},
      {ErrorCode::kStorageFull, 1012, "storage_full", "the database is full; reads keep working", 507},
      {ErrorCode::kStorageError, 1013, "storage_error", "the database failed", 503},
      {ErrorCode::kShuttingDown, 1014, "shutting_down", "the daemon is stopping", 503},
      {ErrorCode::kInternal, 1015, "internal", "internal error", 500},
  };
  return table;
}

const ErrorInfo& Info(ErrorCode code) {
  for (const auto& e : ErrorTable()) {
    if (e.code == code) return e;
  }
  return ErrorTable().back();
}

ApiError::ApiError(ErrorCode code, std::string detail)
    : std::runtime_error(std::string(Info(code).slug) + ": " + detail),
      code_(code),
      detail_(std::move(detail)) {}

nlohmann::json ErrorBody(ErrorCode code, const std::string& detail) {
  const ErrorInfo& info = Info(code);
  nlohmann::json e = {{"code", info.number}, {"slug", info.slug}, {"message", info.message}};
  if (!detail.empty()) e["detail"] = detail;
  return {{"error", e}};
}

}  // namespace icewatch::daemon
