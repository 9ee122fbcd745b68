#include "daemon/rest_server.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <httplib.h>

namespace icewatch::daemon {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

class FakeRuntime : public RuntimeView {
 public:
  std::vector<CameraView> Cameras() override {
    CameraView a;
    a.id = "cam-west";
    a.driver = "fake";
    a.online = online;
    return {a};
  }
  std::vector<PatrolView> Patrols() override {
    PatrolView p;
    p.name = "hourly";
    p.schedule = {{"interval_s", 3600}};
    p.stations = 3;
    p.running = busy;
    return {p};
  }
  TriggerResult TriggerPatrol(const std::string& name) override {
    if (name != "hourly") return TriggerResult::kUnknown;
    if (busy) return TriggerResult::kBusy;
    busy = true;
    return TriggerResult::kStarted;
  }
  // As the runtime does through its measurer: refused while a patrol runs.
  ForgetResult ForgetLearnt() override {
    if (busy) return {true, 0, 0};
    const auto [refs, rolls] = store->DeleteLearnt();
    return {false, refs, rolls};
  }
  bool online = true;
  bool busy = false;
  Store* store = nullptr;
};

class DaemonRestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("icewatch_rest_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    store_ = std::make_unique<Store>((dir_ / "db.sqlite").string());
    runtime_.store = store_.get();
    service_ = std::make_unique<ApiService>(store_.get(), &runtime_, &metrics_);
    service_->SetToken("s3cret");
    server_ = std::make_unique<RestServer>(service_.get(), &metrics_);
    port_ = server_->Start("127.0.0.1", 0);
    client_ = std::make_unique<httplib::Client>("127.0.0.1", port_);
  }
  void TearDown() override {
    server_->Stop();
    fs::remove_all(dir_);
  }
  std::int64_t AddMeasurement(const std::string& iso, double area) {
    MeasurementRecord m;
    m.time = *ParseIso(iso);
    m.patrol = "hourly";
    m.area_m2 = area;
    m.area_sigma_m2 = 10;
    m.ice_fraction = area / 50000;
    m.reservoir_area_m2 = 50000;
    m.coverage = 0.8;
    m.method = "stereo";
    m.quality = "ok";
    ObservationRecord o;
    o.camera_id = "cam-west";
    o.station = "s1";
    o.status = "ok";
    o.time = m.time;
    o.overlay_file = (dir_ / "overlay.jpg").string();
    return store_->InsertMeasurement(m, R"({"type":"FeatureCollection","features":[]})", {o});
  }

  fs::path dir_;
  FakeRuntime runtime_;
  Metrics metrics_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<ApiService> service_;
  std::unique_ptr<RestServer> server_;
  std::unique_ptr<httplib::Client> client_;
  int port_ = 0;
};

struct Case {
  const char* method;
  const char* path;
  const char* auth;  // Authorization header or nullptr
  int status;
  const char* slug;  // expected error slug, or nullptr for success
};

TEST_F(DaemonRestTest, TableOfRequestsBeforeAndAfterFirstMeasurement) {
  const std::vector<Case> before = {
      {"GET", "/api/v1/ice/latest", nullptr, 404, "no_measurement"},
      {"GET", "/api/v1/ice", nullptr, 200, nullptr},
      {"GET", "/api/v1/nope", nullptr, 404, "not_found"},
  };
  auto run = [&](const std::vector<Case>& cases) {
    for (const auto& c : cases) {
      httplib::Headers h;
      if (c.auth) h.emplace("Authorization", c.auth);
      auto res = std::string(c.method) == "GET" ? client_->Get(c.path, h)
                                                 : client_->Post(c.path, h, "", "application/json");
      ASSERT_TRUE(res) << c.path;
      EXPECT_EQ(res->status, c.status) << c.method << " " << c.path << ": " << res->body;
      if (c.slug) {
        Json body = Json::parse(res->body, nullptr, false);
        ASSERT_TRUE(body.contains("error")) << c.path << ": " << res->body;
        EXPECT_EQ(body["error"]["slug"], c.slug) << c.path << ": " << res->body;
      }
    }
  };
  run(before);
  std::int64_t id = AddMeasurement("2026-12-05T10:00:00Z", 1234.5);
  AddMeasurement("2026-12-06T10:00:00Z", 2000);
  { std::ofstream(dir_ / "overlay.jpg") << "\xff\xd8jpeg"; }
  const std::string b = "/api/v1/ice/" + std::to_string(id) + "/boundary.geojson";
  const std::vector<Case> after = {
      {"GET", "/api/v1/ice/latest", nullptr, 200, nullptr},
      {"GET", "/api/v1/ice?limit=0", nullptr, 400, "bad_parameter"},
      {"GET", "/api/v1/ice?limit=abc", nullptr, 400, "bad_parameter"},
      {"GET", "/api/v1/ice?from=yesterday", nullptr, 400, "bad_parameter"},
      {"GET", "/api/v1/ice?from=2026-12-07T00:00:00Z&to=2026-12-01T00:00:00Z", nullptr, 400, "bad_parameter"},
      {"GET", "/api/v1/ice?colour=blue", nullptr, 400, "bad_parameter"},
      {"GET", b.c_str(), nullptr, 200, nullptr},
      {"GET", "/api/v1/ice/999/boundary.geojson", nullptr, 404, "measurement_not_found"},
      {"GET", "/api/v1/ice/x1/boundary.geojson", nullptr, 400, "bad_parameter"},
      {"GET", "/api/v1/cameras", nullptr, 200, nullptr},
      {"GET", "/api/v1/patrols", nullptr, 200, nullptr},
      {"POST", "/api/v1/patrols/hourly/run", nullptr, 401, "unauthorized"},
      {"POST", "/api/v1/patrols/hourly/run", "Bearer wrong", 403, "forbidden"},
      {"POST", "/api/v1/patrols/daily/run", "Bearer s3cret", 404, "unknown_patrol"},
      {"POST", "/api/v1/patrols/hourly/run", "Bearer s3cret", 202, nullptr},
      {"POST", "/api/v1/patrols/hourly/run", "Bearer s3cret", 409, "patrol_busy"},
      {"GET", "/api/v1/observations/1/overlay.jpg", nullptr, 200, nullptr},
      {"GET", "/api/v1/observations/77/overlay.jpg", nullptr, 404, "observation_not_found"},
      {"GET", "/api/v1/openapi.json", nullptr, 200, nullptr},
      {"GET", "/healthz", nullptr, 200, nullptr},
      {"GET", "/readyz", nullptr, 200, nullptr},
      {"GET", "/metrics", nullptr, 200, nullptr},
  };
  run(after);
  auto latest = Json::parse(client_->Get("/api/v1/ice/latest")->body);
  EXPECT_DOUBLE_EQ(latest["area_m2"].get<double>(), 2000.0);
  EXPECT_EQ(latest["time"], "2026-12-06T10:00:00.000Z");
  for (const char* key : {"id", "time", "area_m2", "area_sigma_m2", "ice_fraction",
                          "reservoir_area_m2", "coverage", "method", "patrol", "boundary_url"}) {
    EXPECT_TRUE(latest.contains(key)) << key;
  }
  auto hist = Json::parse(client_->Get("/api/v1/ice?from=2026-12-05T00:00:00Z&to=2026-12-05T23:59:59Z")->body);
  ASSERT_EQ(hist["count"], 1);
  EXPECT_EQ(hist["items"][0]["id"], id);
  auto err = Json::parse(client_->Get("/api/v1/ice?limit=0")->body);
  EXPECT_NE(err["error"]["detail"].get<std::string>().find("limit"), std::string::npos);
  fs::remove(dir_ / "overlay.jpg");
  EXPECT_EQ(client_->Get("/api/v1/observations/1/overlay.jpg")->status, 410);
  runtime_.online = false;
  EXPECT_EQ(client_->Get("/readyz")->status, 503);
  auto metrics = client_->Get("/metrics")->body;
  EXPECT_NE(metrics.find("icewatch_http_requests_total{code=\"404\"}"), std::string::npos);
  auto doc = Json::parse(client_->Get("/api/v1/openapi.json")->body);
  EXPECT_EQ(doc["openapi"], "3.0.3");
  EXPECT_TRUE(doc["paths"].contains("/api/v1/patrols/{name}/run"));
}

TEST_F(DaemonRestTest, ReferencesAreListedAndForgottenWithTheToken) {
  ReferenceRecord r;
  r.station = "s02";
  r.camera_id = "cam-west";
  r.time = *ParseIso("2026-12-05T10:00:00Z");
  r.image = {1, 2, 3};
  r.land = {4, 5};
  r.reported = {12.5, 3.0, 0.4};
  r.azimuth_deg = 12.75;
  r.quality = 0.97;
  store_->PutReference(r);
  store_->PutLearntRoll({"cam-west", -0.05, 0.0004, 3, 0.1, r.time});
  auto list = Json::parse(client_->Get("/api/v1/references")->body);
  ASSERT_EQ(list["references"].size(), 1u);
  EXPECT_EQ(list["references"][0]["station"], "s02");
  EXPECT_DOUBLE_EQ(list["references"][0]["pointing"]["azimuth_deg"].get<double>(), 12.75);
  EXPECT_DOUBLE_EQ(list["references"][0]["quality"].get<double>(), 0.97);
  EXPECT_FALSE(list["references"][0].contains("image")) << "no pixels in the listing";
  ASSERT_EQ(list["rolls"].size(), 1u);
  EXPECT_NEAR(list["rolls"][0]["std_error_deg"].get<double>(), 0.02, 1e-12);

  EXPECT_EQ(client_->Delete("/api/v1/references")->status, 401);
  EXPECT_EQ(client_->Delete("/api/v1/references", httplib::Headers{{"Authorization", "Bearer nope"}})->status,
            403);
  runtime_.busy = true;
  auto busy = client_->Delete("/api/v1/references", httplib::Headers{{"Authorization", "Bearer s3cret"}});
  EXPECT_EQ(busy->status, 409);
  EXPECT_EQ(Json::parse(busy->body)["error"]["slug"], "patrol_busy");
  EXPECT_EQ(store_->ReferenceList().size(), 1u) << "kept while a patrol runs";
  runtime_.busy = false;
  auto ok = client_->Delete("/api/v1/references", httplib::Headers{{"Authorization", "Bearer s3cret"}});
  ASSERT_EQ(ok->status, 200) << ok->body;
  EXPECT_EQ(Json::parse(ok->body)["references_deleted"], 1);
  EXPECT_EQ(Json::parse(ok->body)["rolls_deleted"], 1);
  EXPECT_TRUE(store_->ReferenceList().empty());
  EXPECT_TRUE(store_->LearntRolls().empty());
  auto doc = Json::parse(client_->Get("/api/v1/openapi.json")->body);
  EXPECT_TRUE(doc["paths"]["/api/v1/references"].contains("delete"));
}

// The operator's open-water declaration: token required, every bad field named, shown in the
// listing with the references a declared patrol recorded, and reset with the token.
TEST_F(DaemonRestTest, OpenWaterIsDeclaredListedAndResetWithTheToken) {
  const std::string path = "/api/v1/references/open-water";
  const httplib::Headers token{{"Authorization", "Bearer s3cret"}};
  auto post = [&](const httplib::Headers& h, const std::string& body) {
    auto res = client_->Post(path, h, body, "application/json");
    EXPECT_TRUE(res) << body;
    return res;
  };
  EXPECT_EQ(post({}, "{}")->status, 401);
  EXPECT_EQ(post({{"Authorization", "Bearer nope"}}, "{}")->status, 403);
  EXPECT_FALSE(store_->ActiveOpenWater(Clock::now()).has_value()) << "refused: nothing declared";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"[1, 2]", "body"},
      {"patrols=2", "body"},
      {R"({"patrols": 0})", "body.patrols"},
      {R"({"patrols": 1.5})", "body.patrols"},
      {R"({"patrols": "2"})", "body.patrols"},
      {R"({"expires_in_h": 0})", "body.expires_in_h"},
      {R"({"expires_in_h": 1000})", "body.expires_in_h"},
      {R"({"note": 7})", "body.note"},
      {R"({"patrols": 1, "colour": "blue"})", "body.colour"},
  };
  for (const auto& [body, field] : bad) {
    auto res = post(token, body);
    ASSERT_EQ(res->status, 400) << body << ": " << res->body;
    const Json e = Json::parse(res->body)["error"];
    EXPECT_EQ(e["slug"], "bad_parameter") << body;
    const std::string detail = e["detail"];
    EXPECT_EQ(detail.rfind(field, 0), 0u) << body << " -> " << detail << " should name " << field;
  }
  EXPECT_FALSE(store_->ActiveOpenWater(Clock::now()).has_value()) << "bad bodies declare nothing";

  auto ok =
      post(token, R"({"patrols": 2, "expires_in_h": 6, "note": "autumn, after commissioning"})");
  ASSERT_EQ(ok->status, 202) << ok->body;
  const Json d = Json::parse(ok->body);
  EXPECT_EQ(d["declaration"]["patrols"], 2);
  EXPECT_EQ(d["declaration"]["patrols_done"], 0);
  EXPECT_EQ(d["records_from"], "the next patrol");
  const auto declared = ParseIso(d["declaration"]["declared"]);
  const auto expires = ParseIso(d["declaration"]["expires"]);
  ASSERT_TRUE(declared && expires);
  EXPECT_EQ(std::chrono::duration_cast<std::chrono::minutes>(*expires - *declared).count(), 360);
  const std::int64_t id = d["declaration"]["id"];
  runtime_.busy = true;
  auto during = post(token, "");  // an empty body takes the defaults
  ASSERT_EQ(during->status, 202) << during->body;
  EXPECT_EQ(Json::parse(during->body)["records_from"], "the running patrol");
  EXPECT_EQ(Json::parse(during->body)["declaration"]["patrols"], 1);
  runtime_.busy = false;
  const std::int64_t id2 = Json::parse(during->body)["declaration"]["id"];
  EXPECT_NE(id2, id);
  EXPECT_EQ(store_->ActiveOpenWater(Clock::now())->id, id2) << "the newer one replaces it";

  // A declared patrol's recording, as the measurer stores it; a keyframe of the same view.
  AppearanceRecord a;
  a.station = "s02";
  a.camera_id = "cam-west";
  a.stats_json = R"({"pixels":90000,"l":38.5,"l_spread":2.5,"a":-1.5,"b":-4.0,"texture":1.25})";
  a.frames = 1;
  a.recorded = a.updated = *ParseIso("2026-10-20T11:00:00Z");
  a.patrol = "hourly";
  a.declaration_id = id2;
  a.reported = {12.5, 3.0, 0.4};
  ASSERT_TRUE(store_->PutOpenWaterPatrol(id2, Clock::now(), {a}));
  ReferenceRecord r;
  r.station = "s02";
  r.camera_id = "cam-west";
  r.image = {1};
  r.land = {2};
  store_->PutReference(r);
  r.camera_id = "cam-east";
  store_->PutReference(r);
  Json list = Json::parse(client_->Get("/api/v1/references")->body);
  ASSERT_EQ(list["open_water"].size(), 1u) << list.dump();
  EXPECT_EQ(list["open_water"][0]["station"], "s02");
  EXPECT_EQ(list["open_water"][0]["frames"], 1);
  EXPECT_EQ(list["open_water"][0]["declaration_id"], id2);
  EXPECT_DOUBLE_EQ(list["open_water"][0]["stats"]["l"].get<double>(), 38.5);
  EXPECT_EQ(list["open_water"][0]["recorded"], "2026-10-20T11:00:00.000Z");
  EXPECT_TRUE(list["open_water_declaration"].is_null()) << "its one patrol is done";
  ASSERT_EQ(list["references"].size(), 2u);
  for (const auto& k : list["references"]) {
    EXPECT_EQ(k["open_water_reference"].get<bool>(), k["camera_id"] == "cam-west") << k.dump();
  }

  // Forgetting the keyframes keeps the open-water references (only open water rebuilds them).
  ASSERT_EQ(client_->Delete("/api/v1/references", token)->status, 200);
  EXPECT_EQ(store_->AppearanceList().size(), 1u);

  post(token, R"({"patrols": 3})");
  EXPECT_EQ(client_->Delete(path)->status, 401);
  EXPECT_EQ(client_->Delete(path, httplib::Headers{{"Authorization", "Bearer nope"}})->status, 403);
  EXPECT_EQ(store_->AppearanceList().size(), 1u);
  auto reset = client_->Delete(path, token);
  ASSERT_EQ(reset->status, 200) << reset->body;
  EXPECT_EQ(Json::parse(reset->body)["open_water_references_deleted"], 1);
  EXPECT_EQ(Json::parse(reset->body)["declarations_closed"], 1);
  list = Json::parse(client_->Get("/api/v1/references")->body);
  EXPECT_TRUE(list["open_water"].empty());
  EXPECT_TRUE(list["open_water_declaration"].is_null());

  auto doc = Json::parse(client_->Get("/api/v1/openapi.json")->body);
  EXPECT_TRUE(doc["paths"][path].contains("post"));
  EXPECT_TRUE(doc["paths"][path].contains("delete"));
}

TEST_F(DaemonRestTest, WritesDisabledWithoutToken) {
  service_->SetToken("");
  auto res = client_->Post("/api/v1/patrols/hourly/run", httplib::Headers{{"Authorization", "Bearer x"}}, "", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 403);
  EXPECT_EQ(Json::parse(res->body)["error"]["slug"], "writes_disabled");
}

TEST(DaemonErrorTableTest, SlugsAndNumbersAreUnique) {
  std::set<std::string> slugs;
  std::set<int> numbers;
  for (const auto& e : ErrorTable()) {
    EXPECT_TRUE(slugs.insert(e.slug).second) << e.slug;
    EXPECT_TRUE(numbers.insert(e.number).second) << e.number;
    EXPECT_GE(e.http_status, 400);
    EXPECT_EQ(&Info(e.code), &e);
  }
}

}  // namespace
}  // namespace icewatch::daemon
