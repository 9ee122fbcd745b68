// The REST API's logic without HTTP types: plain request structs in, JSON out, ApiError on
// failure. rest_server.cc is the only HTTP-aware layer.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/errors.h"
#include "daemon/metrics.h"
#include "daemon/store.h"

namespace icewatch::daemon {

struct CameraView {
  std::string id;
  std::string driver;
  bool online = false;
  std::string move_status = "unknown";
  std::optional<drivers::PtzPosition> position;
  std::optional<Clock::time_point> last_status_at;
  std::optional<Clock::time_point> last_frame_at;
  std::uint64_t errors = 0;
  std::uint64_t reconnects = 0;
  double backoff_s = 0.0;
  std::string last_error;
};

struct PatrolView {
  std::string name;
  nlohmann::json schedule;
  int stations = 0;
  bool running = false;
  std::optional<Clock::time_point> next_run;
};

enum class TriggerResult { kStarted, kBusy, kUnknown, kShuttingDown };

// What DELETE /api/v1/references did: refused while a patrol runs, else the counts forgotten.
struct ForgetResult {
  bool busy = false;
  int references = 0;
  int rolls = 0;
};

// What the API needs from the running daemon (implemented by the runtime, faked in tests).
class RuntimeView {
 public:
  virtual ~RuntimeView() = default;
  virtual std::vector<CameraView> Cameras() = 0;
  virtual std::vector<PatrolView> Patrols() = 0;
  virtual TriggerResult TriggerPatrol(const std::string& name) = 0;
  // Forgets the learnt reference keyframes and rolls (the next patrol rebuilds them).
  virtual ForgetResult ForgetLearnt() = 0;
};

// Raw query strings as they arrived; ValidateHistoryQuery turns them into a HistoryQuery.
struct RawHistoryQuery {
  std::optional<std::string> from;
  std::optional<std::string> to;
  std::optional<std::string> limit;
};

struct HistoryQuery {
  std::optional<Clock::time_point> from;
  std::optional<Clock::time_point> to;
  int limit = 100;
};

constexpr int kMaxHistoryLimit = 10000;
HistoryQuery ValidateHistoryQuery(const RawHistoryQuery& raw);
// Path ids: positive decimal integers; ApiError naming `what` otherwise.
std::int64_t ValidateId(const std::string& text, const std::string& what);

// POST /api/v1/references/open-water's body (JSON object, every field optional; an empty body
// takes the defaults).
struct OpenWaterRequest {
  // Patrols to record, the running one included: each folds one frame per station and camera
  // into the references (several under different light make a broader reference). [1, 100].
  int patrols = 1;
  // The declaration lapses after this many hours if its patrols have not run by then (cameras
  // down, no daylight): a declaration made in autumn must not record a lake that froze
  // meanwhile. (0, 720].
  double expires_in_h = 24.0;
  std::string note;  // free text kept with the declaration, at most 500 characters
};
constexpr int kMaxOpenWaterPatrols = 100;
constexpr double kMaxOpenWaterHours = 720.0;
// ApiError kBadParameter naming the field ("body.patrols: ...") on bad input.
OpenWaterRequest ValidateOpenWaterRequest(const std::string& body);

class ApiService {
 public:
  ApiService(Store* store, RuntimeView* runtime, Metrics* metrics);

  // Token for write endpoints ("" disables them). Swapped on reload.
  void SetToken(std::string token);
  // Throws kUnauthorized / kForbidden / kWritesDisabled. authorization: the raw header value.
  void Authorize(const std::optional<std::string>& authorization) const;

  nlohmann::json Latest();
  nlohmann::json History(const HistoryQuery& query);
  std::string BoundaryGeoJson(std::int64_t measurement_id);
  nlohmann::json Cameras();
  nlohmann::json Patrols();
  nlohmann::json RunPatrol(const std::string& name);
  // GET /api/v1/references: the stored reference keyframes (metadata) and learnt rolls.
  nlohmann::json References();
  // DELETE /api/v1/references: kPatrolBusy while a patrol runs.
  nlohmann::json ForgetReferences();
  // POST /api/v1/references/open-water: the operator declares the reservoir open water; the
  // running patrol (if any) and the next ones record each station's open-water reference.
  nlohmann::json DeclareOpenWater(const OpenWaterRequest& request);
  // DELETE /api/v1/references/open-water: forgets the open-water references and closes the
  // active declaration (from the next patrol on; the running one keeps what it loaded).
  nlohmann::json ForgetOpenWater();
  // The overlay image's file path (exists at the time of the call).
  std::string OverlayPath(std::int64_t observation_id);
  nlohmann::json Ready(bool* ready);
  std::string MetricsText();

  static nlohmann::json MeasurementJson(const MeasurementRecord& m);

 private:
  Store* store_;
  RuntimeView* runtime_;
  Metrics* metrics_;
  mutable std::mutex token_mutex_;
  std::string token_;
};

}  // namespace icewatch::daemon
