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
