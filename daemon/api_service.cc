#include "daemon/api_service.h"

#include <openssl/crypto.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <set>

namespace icewatch::daemon {

namespace {

using Json = nlohmann::json;

Json OptTime(const std::optional<Clock::time_point>& t) {
  return t ? Json(FormatIso(*t)) : Json(nullptr);
}
Json OptNum(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }
Json PoseJson(const std::optional<drivers::PtzPosition>& p) {
  if (!p) return nullptr;
  return {{"pan_deg", p->pan_deg}, {"tilt_deg", p->tilt_deg}, {"zoom", p->zoom}};
}

// Store failures reach the client as one of two table entries.
template <typename F>
auto Guard(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const StoreError& e) {
    throw ApiError(e.disk_full() ? ErrorCode::kStorageFull : ErrorCode::kStorageError, e.what());
  }
}

std::optional<Clock::time_point> ParseTimeParam(const std::optional<std::string>& v,
                                                const char* name) {
  if (!v) return std::nullopt;
  auto t = ParseIso(*v);
  if (!t) {
    throw ApiError(ErrorCode::kBadParameter,
                   std::string(name) + "=\"" + *v +
                       "\": expected an ISO 8601 UTC time such as 2026-12-05T10:00:00Z");
  }
  return t;
}

// A patrol served as open water because the operator declared it: which declaration, and
// this patrol's number among its patrols; null for a measured patrol.
Json OpenWaterProvenance(const MeasurementRecord& m) {
  if (!m.open_water_declaration_id) return nullptr;
  return {{"id", *m.open_water_declaration_id},
          {"declared", OptTime(m.open_water_declared)},
          {"note", m.open_water_note},
          {"patrol", m.open_water_patrol},
          {"patrols", m.open_water_patrols}};
}

}  // namespace

HistoryQuery ValidateHistoryQuery(const RawHistoryQuery& raw) {
  HistoryQuery q;
  q.from = ParseTimeParam(raw.from, "from");
  q.to = ParseTimeParam(raw.to, "to");
  if (q.from && q.to && *q.from > *q.to) {
    throw ApiError(ErrorCode::kBadParameter,
                   "from=\"" + *raw.from + "\" is after to=\"" + *raw.to + "\"");
  }
  if (raw.limit) {
    int limit = 0;
    const char* b = raw.limit->data();
    const char* e = b + raw.limit->size();
    auto [ptr, ec] = std::from_chars(b, e, limit);
    if (ec != std::errc() || ptr != e || limit < 1 || limit > kMaxHistoryLimit) {
      throw ApiError(ErrorCode::kBadParameter,
                     "limit=\"" + *raw.limit + "\": expected an integer in [1, " +
                         std::to_string(kMaxHistoryLimit) + "]");
    }
    q.limit = limit;
  }
  return q;
}

std::int64_t ValidateId(const std::string& text, const std::string& what) {
  std::int64_t id = 0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (ec != std::errc() || ptr != text.data() + text.size() || id < 1) {
    throw ApiError(ErrorCode::kBadParameter,
                   what + "=\"" + text + "\": expected a positive integer id");
  }
  return id;
}

OpenWaterRequest ValidateOpenWaterRequest(const std::string& body) {
  OpenWaterRequest r;
  if (body.find_first_not_of(" \t\r\n") == std::string::npos) return r;
  const Json j = Json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    throw ApiError(ErrorCode::kBadParameter,
                   "body: expected a JSON object such as {\"patrols\": 1, \"expires_in_h\": 24}");
  }
  for (const auto& [key, value] : j.items()) {
    if (key == "patrols") {
      if (!value.is_number_integer() || value.get<std::int64_t>() < 1 ||
          value.get<std::int64_t>() > kMaxOpenWaterPatrols) {
        throw ApiError(ErrorCode::kBadParameter, "body.patrols=" + value.dump() +
                                                     ": expected an integer in [1, " +
                                                     std::to_string(kMaxOpenWaterPatrols) + "]");
      }
      r.patrols = value.get<int>();
    } else if (key == "expires_in_h") {
      if (!value.is_number() || !(value.get<double>() > 0.0) ||
          value.get<double>() > kMaxOpenWaterHours) {
        throw ApiError(ErrorCode::kBadParameter,
                       "body.expires_in_h=" + value.dump() + ": expected hours in (0, 720]");
      }
      r.expires_in_h = value.get<double>();
    } else if (key == "note") {
      if (!value.is_string() || value.get<std::string>().size() > 500) {
        throw ApiError(ErrorCode::kBadParameter,
                       "body.note: expected a string of at most 500 characters");
      }
      r.note = value.get<std::string>();
    } else {
      throw ApiError(ErrorCode::kBadParameter,
                     "body." + key + ": unknown field (expected patrols, expires_in_h, note)");
    }
  }
  return r;
}

ApiService::ApiService(Store* store, RuntimeView* runtime, Metrics* metrics)
    : store_(store), runtime_(runtime), metrics_(metrics) {}

void ApiService::SetToken(std::string token) {
  std::lock_guard lock(token_mutex_);
  token_ = std::move(token);
}

void ApiService::Authorize(const std::optional<std::string>& authorization) const {
  std::lock_guard lock(token_mutex_);
  if (token_.empty()) throw ApiError(ErrorCode::kWritesDisabled, "set api.token_file");
  const std::string prefix = "Bearer ";
  if (!authorization || authorization->compare(0, prefix.size(), prefix) != 0) {
    throw ApiError(ErrorCode::kUnauthorized, "send Authorization: Bearer <token>");
  }
  std::string given = authorization->substr(prefix.size());
  // Constant-time comparison: the token must not leak through timing.
  if (given.size() != token_.size() ||
      CRYPTO_memcmp(given.data(), token_.data(), token_.size()) != 0) {
    throw ApiError(ErrorCode::kForbidden, "the token does not match api.token_file");
  }
}

Json ApiService::MeasurementJson(const MeasurementRecord& m) {
  return {{"id", m.id},
          {"time", FormatIso(m.time)},
          {"area_m2", OptNum(m.area_m2)},
          {"area_sigma_m2", OptNum(m.area_sigma_m2)},
          {"ice_fraction", OptNum(m.ice_fraction)},
          {"reservoir_area_m2", m.reservoir_area_m2},
          {"coverage", m.coverage},
          // area_m2 = observed_ice_m2 + estimated_ice_m2: the part no camera saw this patrol
          // (unobserved_area_m2) is estimated, with its own sigma.
          {"observed_area_m2", m.reservoir_area_m2 * m.coverage},
          {"observed_ice_m2", OptNum(m.observed_ice_m2)},
          {"unobserved_area_m2", OptNum(m.unobserved_area_m2)},
          {"estimated_ice_m2", OptNum(m.estimated_ice_m2)},
          {"estimated_ice_sigma_m2", OptNum(m.estimated_ice_sigma_m2)},
          {"method", m.method},
          {"quality", m.quality},
          {"patrol", m.patrol},
          {"stations_ok", m.stations_ok},
          {"stations_total", m.stations_total},
          {"open_water_declaration", OpenWaterProvenance(m)},
          {"boundary_url", "/api/v1/ice/" + std::to_string(m.id) + "/boundary.geojson"}};
}

Json ApiService::Latest() {
  auto m = Guard([&] { return store_->Latest(); });
  if (!m) throw ApiError(ErrorCode::kNoMeasurement, "no patrol has stored a measurement yet");
  return MeasurementJson(*m);
}

Json ApiService::History(const HistoryQuery& q) {
  auto rows = Guard([&] { return store_->History(q.from, q.to, q.limit); });
  Json items = Json::array();
  for (const auto& m : rows) items.push_back(MeasurementJson(m));
  return {{"count", items.size()}, {"items", items}};
}

std::string ApiService::BoundaryGeoJson(std::int64_t id) {
  auto b = Guard([&] { return store_->Boundary(id); });
  if (!b) throw ApiError(ErrorCode::kMeasurementNotFound, "id=" + std::to_string(id));
  return *b;
}

Json ApiService::Cameras() {
  Json out = Json::array();
  for (const auto& c : runtime_->Cameras()) {
    out.push_back({{"id", c.id},
                   {"driver", c.driver},
                   {"online", c.online},
                   {"move_status", c.move_status},
                   {"position", PoseJson(c.position)},
                   {"last_status_at", OptTime(c.last_status_at)},
                   {"last_frame_at", OptTime(c.last_frame_at)},
                   {"errors", c.errors},
                   {"reconnects", c.reconnects},
                   {"backoff_s", c.backoff_s},
                   {"last_error", c.last_error}});
  }
  return {{"cameras", out}};
}

Json ApiService::Patrols() {
  Json out = Json::array();
  for (const auto& p : runtime_->Patrols()) {
    auto last = Guard([&] { return store_->LastRun(p.name); });
    Json last_json = nullptr;
    if (last) {
      last_json = {{"id", last->id},
                   {"trigger", last->trigger},
                   {"started", FormatIso(last->started)},
                   {"finished", OptTime(last->finished)},
                   {"status", last->status},
                   {"stations_ok", last->stations_ok},
                   {"stations_failed", last->stations_failed},
                   {"duration_s", OptNum(last->duration_s)}};
    }
    out.push_back({{"name", p.name},
                   {"schedule", p.schedule},
                   {"stations", p.stations},
                   {"running", p.running},
                   {"last_run", last_json},
                   {"next_run", OptTime(p.next_run)}});
  }
  return {{"patrols", out}};
}

Json ApiService::RunPatrol(const std::string& name) {
  switch (runtime_->TriggerPatrol(name)) {
    case TriggerResult::kStarted: return {{"patrol", name}, {"status", "started"}};
    case TriggerResult::kBusy: throw ApiError(ErrorCode::kPatrolBusy, "patrol " + name);
    case TriggerResult::kUnknown: throw ApiError(ErrorCode::kUnknownPatrol, "name=\"" + name + "\"");
    case TriggerResult::kShuttingDown: throw ApiError(ErrorCode::kShuttingDown, "");
  }
  throw ApiError(ErrorCode::kInternal, "unexpected trigger result");
}

namespace {
Json DeclarationJson(const OpenWaterDeclaration& d) {
  return {{"id", d.id},
          {"declared", FormatIso(d.declared)},
          {"expires", FormatIso(d.expires)},
          {"patrols", d.patrols},
          {"patrols_done", d.patrols_done},
          {"note", d.note}};
}
}  // namespace

Json ApiService::References() {
  const std::vector<AppearanceRecord> appearance = Guard([&] { return store_->AppearanceList(); });
  std::set<std::pair<std::string, std::string>> with_open_water;
  Json open_water = Json::array();
  for (const auto& a : appearance) {
    with_open_water.insert({a.station, a.camera_id});
    Json stats = Json::parse(a.stats_json, nullptr, false);
    open_water.push_back({{"station", a.station},
                          {"camera_id", a.camera_id},
                          {"frames", a.frames},
                          {"recorded", FormatIso(a.recorded)},
                          {"updated", FormatIso(a.updated)},
                          {"patrol", a.patrol},
                          {"patrol_run_id", a.patrol_run_id ? Json(*a.patrol_run_id) : Json()},
                          {"declaration_id", a.declaration_id ? Json(*a.declaration_id) : Json()},
                          {"reported", PoseJson(a.reported)},
                          {"stats", stats.is_discarded() ? Json() : stats}});
  }
  const auto active = Guard([&] { return store_->ActiveOpenWater(Clock::now()); });
  Json refs = Json::array();
  for (const auto& r : Guard([&] { return store_->ReferenceList(); })) {
    refs.push_back({{"station", r.station},
                    {"camera_id", r.camera_id},
                    {"time", FormatIso(r.time)},
                    {"reported", PoseJson(r.reported)},
                    {"pointing",
                     {{"azimuth_deg", r.azimuth_deg},
                      {"depression_deg", r.depression_deg},
                      {"roll_deg", r.roll_deg}}},
                    {"absolute_depression_sigma_deg", r.absolute_depression_sigma_deg},
                    {"quality", r.quality},
                    {"poor_patrols", r.poor_patrols},
                    {"open_water_reference", with_open_water.count({r.station, r.camera_id}) > 0}});
  }
  Json rolls = Json::array();
  for (const auto& r : Guard([&] { return store_->LearntRolls(); })) {
    rolls.push_back({{"camera_id", r.camera_id},
                     {"roll_correction_deg", r.roll_correction_deg},
                     {"std_error_deg", std::sqrt(r.variance_deg2)},
                     {"patrols", r.patrols},
                     {"calibration_roll_deg", r.calibration_roll_deg},
                     {"time", FormatIso(r.time)}});
  }
  return {{"references", refs},
          {"rolls", rolls},
          {"open_water", open_water},
          {"open_water_declaration", active ? DeclarationJson(*active) : Json()}};
}

Json ApiService::DeclareOpenWater(const OpenWaterRequest& request) {
  OpenWaterDeclaration d;
  d.declared = Clock::now();
  d.expires = d.declared + std::chrono::milliseconds(static_cast<std::int64_t>(
                               std::llround(request.expires_in_h * 3.6e6)));
  d.patrols = request.patrols;
  d.note = request.note;
  d.id = Guard([&] { return store_->DeclareOpenWater(d); });
  bool running = false;
  for (const auto& p : runtime_->Patrols()) running = running || p.running;
  return {{"declaration", DeclarationJson(d)},
          {"records_from", running ? "the running patrol" : "the next patrol"}};
}

Json ApiService::ForgetOpenWater() {
  const auto [refs, declarations] = Guard([&] { return store_->DeleteAppearance(); });
  return {{"open_water_references_deleted", refs}, {"declarations_closed", declarations}};
}

Json ApiService::ForgetReferences() {
  const ForgetResult r = Guard([&] { return runtime_->ForgetLearnt(); });
  if (r.busy) throw ApiError(ErrorCode::kPatrolBusy, "wait for the running patrol to finish");
  return {{"references_deleted", r.references}, {"rolls_deleted", r.rolls}};
}

std::string ApiService::OverlayPath(std::int64_t id) {
  auto o = Guard([&] { return store_->Observation(id); });
  if (!o) throw ApiError(ErrorCode::kObservationNotFound, "id=" + std::to_string(id));
  std::error_code ec;
  if (o->overlay_file.empty() || !std::filesystem::is_regular_file(o->overlay_file, ec)) {
    throw ApiError(ErrorCode::kOverlayGone, "observation " + std::to_string(id));
  }
  return o->overlay_file;
}

Json ApiService::Ready(bool* ready) {
  bool db_ok = store_->Ping();
  Json cams = Json::array();
  int online = 0;
  auto cameras = runtime_->Cameras();
  for (const auto& c : cameras) {
    online += c.online ? 1 : 0;
    cams.push_back({{"id", c.id}, {"online", c.online}, {"last_error", c.last_error}});
  }
  // Ready = the database answers and at least one camera does: with one camera down the
  // daemon still measures what it can (and says so in coverage).
  *ready = db_ok && (cameras.empty() || online > 0);
  return {{"ready", *ready},
          {"database", db_ok ? "ok" : "failed"},
          {"cameras_online", online},
          {"cameras", cams}};
}

std::string ApiService::MetricsText() { return metrics_->Render(); }

}  // namespace icewatch::daemon
