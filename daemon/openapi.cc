// The OpenAPI 3.0 description of the REST API; error responses come from the one error table.
#include "daemon/errors.h"
#include "daemon/rest_server.h"

namespace icewatch::daemon {

namespace {

using Json = nlohmann::json;

Json Ref(const std::string& name) { return {{"$ref", "#/components/schemas/" + name}}; }

Json JsonResponse(const std::string& description, const Json& schema) {
  return {{"description", description}, {"content", {{"application/json", {{"schema", schema}}}}}};
}

// The error responses an operation can give, by table entry.
Json WithErrors(Json responses, const std::vector<ErrorCode>& codes) {
  for (ErrorCode c : codes) {
    const ErrorInfo& e = Info(c);
    std::string status = std::to_string(e.http_status);
    std::string text = std::string(e.slug) + ": " + e.message;
    if (responses.contains(status)) {
      responses[status]["description"] =
          responses[status]["description"].get<std::string>() + "; " + text;
    } else {
      responses[status] = JsonResponse(text, Ref("Error"));
    }
  }
  return responses;
}

Json IdParam(const std::string& description) {
  return {{"name", "id"},
          {"in", "path"},
          {"required", true},
          {"description", description},
          {"schema", {{"type", "integer"}, {"minimum", 1}}}};
}

}  // namespace

Json OpenApiDocument() {
  const std::vector<ErrorCode> common = {ErrorCode::kStorageError, ErrorCode::kInternal};
  Json error_slugs = Json::array();
  for (const auto& e : ErrorTable()) error_slugs.push_back(e.slug);

  Json schemas = {
      {"Error",
       {{"type", "object"},
        {"required", {"error"}},
        {"properties",
         {{"error",
           {{"type", "object"},
            {"required", {"code", "slug", "message"}},
            {"properties",
             {{"code", {{"type", "integer"}}},
              {"slug", {{"type", "string"}, {"enum", error_slugs}}},
              {"message", {{"type", "string"}}},
              {"detail", {{"type", "string"}}}}}}}}}}},
      {"Measurement",
       {{"type", "object"},
        {"required", {"id", "time", "area_m2", "area_sigma_m2", "ice_fraction",
                      "reservoir_area_m2", "coverage", "method", "patrol", "boundary_url"}},
        {"properties",
         {{"id", {{"type", "integer"}}},
          {"time", {{"type", "string"}, {"format", "date-time"}}},
          {"area_m2", {{"type", "number"}, {"nullable", true},
                       {"description", "ice area of the whole reservoir: observed_ice_m2 + "
                                       "estimated_ice_m2"}}},
          {"area_sigma_m2", {{"type", "number"}, {"nullable", true},
                             {"description", "1 sigma: the boundary's pointing, registration "
                                             "and segmentation errors and the unobserved "
                                             "estimate's"}}},
          {"ice_fraction", {{"type", "number"}, {"nullable", true},
                            {"description", "area_m2 / reservoir_area_m2"}}},
          {"observed_area_m2", {{"type", "number"},
                                {"description", "the part of the reservoir seen this patrol"}}},
          {"observed_ice_m2", {{"type", "number"}, {"nullable", true},
                               {"description", "ice in the observed part"}}},
          {"unobserved_area_m2", {{"type", "number"}, {"nullable", true},
                                  {"description", "the part no camera saw this patrol"}}},
          {"estimated_ice_m2", {{"type", "number"}, {"nullable", true},
                                {"description", "ice estimated in the unobserved part (from "
                                                "its observed surroundings, or the previous "
                                                "patrol's map)"}}},
          {"estimated_ice_sigma_m2", {{"type", "number"}, {"nullable", true},
                                      {"description", "1 sigma of estimated_ice_m2"}}},
          {"reservoir_area_m2", {{"type", "number"}}},
          {"coverage", {{"type", "number"}, {"minimum", 0}, {"maximum", 1},
                        {"description", "share of the reservoir observed by this patrol"}}},
          {"method", {{"type", "string"}}},
          {"quality", {{"type", "string"}, {"enum", {"ok", "partial", "failed"}}}},
          {"patrol", {{"type", "string"}}},
          {"stations_ok", {{"type", "integer"}}},
          {"stations_total", {{"type", "integer"}}},
          {"open_water_declaration",
           {{"type", "object"}, {"nullable", true},
            {"description", "set when the patrol ran under the operator's open-water "
                            "declaration and is served as open water (ice 0): the "
                            "declaration's id, declared, note, and this patrol's number "
                            "(patrol) among its patrols"}}},
          {"boundary_url", {{"type", "string"}}}}}}},
      {"History",
       {{"type", "object"},
        {"properties",
         {{"count", {{"type", "integer"}}},
          {"items", {{"type", "array"}, {"items", Ref("Measurement")}}}}}}},
      {"Object", {{"type", "object"}}},
  };

  Json paths;
  paths["/api/v1/ice/latest"]["get"] = {
      {"summary", "The latest ice measurement"},
      {"responses", WithErrors({{"200", JsonResponse("latest measurement", Ref("Measurement"))}},
                               {ErrorCode::kNoMeasurement, ErrorCode::kStorageError,
                                ErrorCode::kInternal})}};
  paths["/api/v1/ice"]["get"] = {
      {"summary", "Measurement history, newest first"},
      {"parameters",
       {{{"name", "from"}, {"in", "query"}, {"schema", {{"type", "string"}, {"format", "date-time"}}}},
        {{"name", "to"}, {"in", "query"}, {"schema", {{"type", "string"}, {"format", "date-time"}}}},
        {{"name", "limit"},
         {"in", "query"},
         {"schema", {{"type", "integer"}, {"minimum", 1}, {"maximum", kMaxHistoryLimit},
                     {"default", 100}}}}}},
      {"responses", WithErrors({{"200", JsonResponse("history", Ref("History"))}},
                               {ErrorCode::kBadParameter, ErrorCode::kStorageError,
                                ErrorCode::kInternal})}};
  paths["/api/v1/ice/{id}/boundary.geojson"]["get"] = {
      {"summary", "Ice boundary polygons of a measurement (RFC 7946, WGS84)"},
      {"parameters", {IdParam("measurement id")}},
      {"responses",
       WithErrors({{"200", {{"description", "FeatureCollection"},
                            {"content", {{"application/geo+json", {{"schema", Ref("Object")}}}}}}}},
                  {ErrorCode::kBadParameter, ErrorCode::kMeasurementNotFound,
                   ErrorCode::kStorageError})}};
  paths["/api/v1/cameras"]["get"] = {
      {"summary", "Camera health: online, last status and frame, errors, reconnects"},
      {"responses", WithErrors({{"200", JsonResponse("cameras", Ref("Object"))}}, common)}};
  paths["/api/v1/patrols"]["get"] = {
      {"summary", "Patrols with schedule, last and next run"},
      {"responses", WithErrors({{"200", JsonResponse("patrols", Ref("Object"))}}, common)}};
  paths["/api/v1/patrols/{name}/run"]["post"] = {
      {"summary", "Start a patrol now"},
      {"security", {{{"bearer", Json::array()}}}},
      {"parameters",
       {{{"name", "name"}, {"in", "path"}, {"required", true}, {"schema", {{"type", "string"}}}}}},
      {"responses",
       WithErrors({{"202", JsonResponse("started", Ref("Object"))}},
                  {ErrorCode::kUnauthorized, ErrorCode::kForbidden, ErrorCode::kWritesDisabled,
                   ErrorCode::kUnknownPatrol, ErrorCode::kPatrolBusy, ErrorCode::kShuttingDown})}};
  paths["/api/v1/references"]["get"] = {
      {"summary",
       "What the patrols learnt and keep across restarts: the reference keyframe of each "
       "station and camera (frame time, reported pose, pointing, last registration quality, "
       "open_water_reference: whether the station has an open-water reference for the camera), "
       "each camera's learnt roll correction, the open-water appearance references (open_water: "
       "station, camera_id, frames, recorded, updated, patrol, patrol_run_id, declaration_id, "
       "reported, stats {pixels, l, l_spread, a, b, texture} in CIELAB) and the active "
       "open-water declaration (open_water_declaration, null when none)"},
      {"responses", WithErrors({{"200", JsonResponse("references and rolls", Ref("Object"))}},
                               {ErrorCode::kStorageError})}};
  paths["/api/v1/references"]["delete"] = {
      {"summary",
       "Forget every reference keyframe and learnt roll (e.g. after re-aiming or recalibrating "
       "a camera); the next patrol builds them again. Refused while a patrol runs. The "
       "open-water references stay (DELETE /api/v1/references/open-water)"},
      {"security", {{{"bearer", Json::array()}}}},
      {"responses",
       WithErrors({{"200", JsonResponse("references_deleted, rolls_deleted", Ref("Object"))}},
                  {ErrorCode::kUnauthorized, ErrorCode::kForbidden, ErrorCode::kWritesDisabled,
                   ErrorCode::kPatrolBusy, ErrorCode::kStorageError})}};
  paths["/api/v1/references/open-water"]["post"] = {
      {"summary",
       "Declare the reservoir open water (after commissioning, in autumn): the running patrol "
       "(if any) and the next ones, up to `patrols` and within `expires_in_h` hours, record each "
       "station's surface per camera as its open-water reference, which the segmentation then "
       "compares one-class frames with. Without a declaration nothing is recorded. A new "
       "declaration replaces the active one"},
      {"security", {{{"bearer", Json::array()}}}},
      {"requestBody",
       {{"required", false},
        {"content",
         {{"application/json",
           {{"schema",
             {{"type", "object"},
              {"additionalProperties", false},
              {"properties",
               {{"patrols",
                 {{"type", "integer"}, {"minimum", 1}, {"maximum", 100}, {"default", 1}}},
                {"expires_in_h",
                 {{"type", "number"},
                  {"exclusiveMinimum", true},
                  {"minimum", 0},
                  {"maximum", 720},
                  {"default", 24}}},
                {"note", {{"type", "string"}, {"maxLength", 500}}}}}}}}}}}}},
      {"responses",
       WithErrors({{"202", JsonResponse("declaration {id, declared, expires, patrols, "
                                        "patrols_done, note}, records_from",
                                        Ref("Object"))}},
                  {ErrorCode::kBadParameter, ErrorCode::kUnauthorized, ErrorCode::kForbidden,
                   ErrorCode::kWritesDisabled, ErrorCode::kStorageError})}};
  paths["/api/v1/references/open-water"]["delete"] = {
      {"summary",
       "Forget every open-water reference and close the active declaration (e.g. after "
       "re-planning the patrol). They come back only from a declared open-water patrol. The "
       "running patrol keeps the references it loaded"},
      {"security", {{{"bearer", Json::array()}}}},
      {"responses",
       WithErrors({{"200", JsonResponse("open_water_references_deleted, declarations_closed",
                                        Ref("Object"))}},
                  {ErrorCode::kUnauthorized, ErrorCode::kForbidden, ErrorCode::kWritesDisabled,
                   ErrorCode::kStorageError})}};
  paths["/api/v1/observations/{id}/overlay.jpg"]["get"] = {
      {"summary", "A camera frame with the detected ice edge drawn"},
      {"parameters", {IdParam("observation id")}},
      {"responses",
       WithErrors({{"200", {{"description", "JPEG image"},
                            {"content", {{"image/jpeg", {{"schema", {{"type", "string"},
                                                                     {"format", "binary"}}}}}}}}}},
                  {ErrorCode::kBadParameter, ErrorCode::kObservationNotFound,
                   ErrorCode::kOverlayGone})}};
  paths["/healthz"]["get"] = {{"summary", "Process alive"},
                              {"responses", {{"200", JsonResponse("alive", Ref("Object"))}}}};
  paths["/readyz"]["get"] = {
      {"summary", "Ready: database answers and at least one camera is online"},
      {"responses", {{"200", JsonResponse("ready", Ref("Object"))},
                     {"503", JsonResponse("not ready", Ref("Object"))}}}};
  paths["/metrics"]["get"] = {
      {"summary", "Prometheus text exposition"},
      {"responses", {{"200", {{"description", "metrics"},
                              {"content", {{"text/plain", {{"schema", {{"type", "string"}}}}}}}}}}}};

  return {{"openapi", "3.0.3"},
          {"info", {{"title", "icewatchd"}, {"version", "1"},
                    {"description", "Reservoir ice area from two PTZ cameras"}}},
          {"paths", paths},
          {"components",
           {{"schemas", schemas},
            {"securitySchemes", {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}}}}}}};
}

}  // namespace icewatch::daemon
