#include "daemon/patrol_runner.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <thread>

#include "daemon/fake_camera.h"
#include "daemon/station_planner.h"

namespace icewatch::daemon {
namespace {

namespace fs = std::filesystem;

Config TestConfig(const fs::path& dir) {
  Config cfg;
  cfg.site.lat_deg = 41.2;
  cfg.site.lon_deg = 116.6;
  cfg.site.shoreline_enu = {{-100, -100}, {100, -100}, {100, 100}, {-100, 100}};
  cfg.site.reservoir_area_m2 = 40000;
  for (const char* id : {"a", "b"}) {
    CameraConfig c;
    c.id = id;
    c.driver = "fake";
    c.position_enu = {std::string(id) == "a" ? -60.0 : 60.0, -120, 10};
    c.lens.zoom_curve_mm = {{0, 4.8}, {1, 120}};
    c.timeouts.steady_s = 0.05;
    c.timeouts.move_s = 2;
    c.timeouts.frame_s = 1;
    cfg.cameras.push_back(c);
  }
  PatrolConfig p;
  p.name = "test";
  for (int i = 0; i < 3; ++i) {
    StationConfig st;
    st.name = "s" + std::to_string(i);
    st.targets["a"].position = drivers::PtzPosition{10.0 * i, 10, 0.1};
    st.targets["b"].position = drivers::PtzPosition{-10.0 * i, 10, 0.1};
    p.stations.push_back(st);
  }
  cfg.patrols.push_back(p);
  cfg.storage.database = (dir / "db.sqlite").string();
  cfg.storage.image_dir = (dir / "images").string();
  cfg.measurement.method = "fixed";
  cfg.measurement.fixed_area_m2 = 12000;
  return cfg;
}

class DaemonPatrolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("icewatch_patrol_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    cfg_ = TestConfig(dir_);
    store_ = std::make_unique<Store>(cfg_.storage.database);
    measurer_ = MakeStationMeasurer(cfg_);
  }
  void TearDown() override {
    for (auto& w : workers_) w->Stop();
    fs::remove_all(dir_);
  }
  std::map<std::string, CameraWorker*> Workers(int b_fail_after_moves) {
    std::map<std::string, CameraWorker*> out;
    for (const auto& c : cfg_.cameras) {
      FakeCameraOptions o;
      o.move_ms = 60;
      o.width = 160;
      o.height = 90;
      if (c.id == "b") o.fail_after_moves = b_fail_after_moves;
      FakeCamera cam = MakeFakeCamera(c.id, o);
      workers_.push_back(std::make_unique<CameraWorker>(
          c, std::move(cam.ptz), std::move(cam.frames), &metrics_,
          [this](const CameraEventRecord& e) { store_->InsertCameraEvent(e); }));
      workers_.back()->Start();
      out[c.id] = workers_.back().get();
    }
    return out;
  }

  // A started worker for camera "a" (a fake head moving in 60 ms unless `o` says otherwise)
  // over `stream` (the fake's own stream if null); TearDown stops it.
  CameraWorker* StartWorker(std::unique_ptr<drivers::FrameSource> stream,
                            FakeCameraOptions o = {.move_ms = 60},
                            std::optional<CameraConfig> config = std::nullopt) {
    FakeCamera cam = MakeFakeCamera("a", o);
    workers_.push_back(
        std::make_unique<CameraWorker>(config ? *config : cfg_.cameras[0], std::move(cam.ptz),
                                       stream ? std::move(stream) : std::move(cam.frames),
                                       &metrics_, [](const CameraEventRecord&) {}));
    workers_.back()->Start();
    return workers_.back().get();
  }
  // A visit to pan 25, tilt 8, zoom 0.2 (speed 1, no dwell).
  static StationCapture VisitStation(CameraWorker* worker) {
    StationTarget target;
    target.position = drivers::PtzPosition{25, 8, 0.2};
    return worker->Visit("s", target, 1.0, 0.0, nullptr).get();
  }

  fs::path dir_;
  Config cfg_;
  Metrics metrics_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<StationMeasurer> measurer_;
  std::vector<std::unique_ptr<CameraWorker>> workers_;
};

TEST_F(DaemonPatrolTest, FullPatrolStoresMeasurementObservationsAndOverlays) {
  PatrolRunner runner(store_.get(), &metrics_, measurer_.get());
  auto out = runner.Run(cfg_, cfg_.patrols[0], Workers(-1), "test", nullptr);
  EXPECT_EQ(out.status, "ok");
  EXPECT_EQ(out.stations_ok, 3);
  auto m = store_->Latest();
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->id, out.measurement_id);
  EXPECT_DOUBLE_EQ(*m->area_m2, 12000);
  EXPECT_DOUBLE_EQ(m->coverage, 1.0);
  EXPECT_EQ(m->quality, "ok");
  auto obs = store_->Observations(m->id);
  ASSERT_EQ(obs.size(), 6u);
  for (const auto& o : obs) {
    EXPECT_EQ(o.status, "ok");
    ASSERT_TRUE(o.reported.has_value());
    EXPECT_TRUE(fs::exists(o.overlay_file)) << o.overlay_file;
  }
  auto geo = nlohmann::json::parse(*store_->Boundary(m->id));
  EXPECT_EQ(geo["type"], "FeatureCollection");
  auto ring = geo["features"][0]["geometry"]["coordinates"][0];
  ASSERT_EQ(ring.size(), 5u);  // closed
  EXPECT_EQ(ring.front(), ring.back());
  EXPECT_NEAR(ring[0][0].get<double>(), 116.6 - 100 / (111320 * std::cos(41.2 * M_PI / 180)), 2e-5);
  EXPECT_NEAR(ring[0][1].get<double>(), 41.2 - 100 / 111034.0, 2e-5);
  EXPECT_EQ(store_->LastRun("test")->status, "ok");
  EXPECT_EQ(metrics_.Get("icewatch_camera_up", {{"camera", "a"}}), 1.0);
}

TEST_F(DaemonPatrolTest, CameraDownMidPatrolIsRecordedAndPatrolGoesOn) {
  PatrolRunner runner(store_.get(), &metrics_, measurer_.get());
  auto out = runner.Run(cfg_, cfg_.patrols[0], Workers(1), "test", nullptr);
  EXPECT_EQ(out.status, "partial");
  EXPECT_EQ(out.stations_ok, 1);
  EXPECT_EQ(out.stations_failed, 2);
  auto m = store_->Latest();
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->coverage, 1.0 / 3.0, 1e-9);
  EXPECT_EQ(m->quality, "partial");
  int down = 0;
  for (const auto& o : store_->Observations(m->id)) down += o.status == "camera_down";
  EXPECT_EQ(down, 2);
  EXPECT_EQ(metrics_.Get("icewatch_camera_up", {{"camera", "b"}}), 0.0);
  auto events = store_->CameraEvents("b", 10);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, "offline");
}

TEST_F(DaemonPatrolTest, AbortStopsThePatrol) {
  PatrolRunner runner(store_.get(), &metrics_, measurer_.get());
  std::atomic<bool> abort{true};
  auto out = runner.Run(cfg_, cfg_.patrols[0], Workers(-1), "test", &abort);
  EXPECT_EQ(out.status, "aborted");
  EXPECT_EQ(out.stations_ok, 0);
}

// A visit keeps its semantics: steady only once the head is idle and the position stayed put
// for steady_s, and the frame was captured after that moment.
TEST_F(DaemonPatrolTest, VisitWaitsForIdleAndSteadyThenTakesAFreshFrame) {
  auto workers = Workers(-1);
  const auto sent = drivers::Clock::now();
  StationTarget target;
  target.position = drivers::PtzPosition{25, 8, 0.2};
  StationCapture c = workers.at("a")->Visit("s", target, 1.0, 0.0, nullptr).get();
  ASSERT_TRUE(c.ok()) << c.status << ": " << c.detail;
  // move_ms 60 + steady_s 0.05 at the least (a lower bound: no speed assertion).
  EXPECT_GE(c.steady_at - sent, std::chrono::milliseconds(110));
  ASSERT_TRUE(c.frame.has_value());
  EXPECT_GT(c.frame->captured_at, c.steady_at);
  ASSERT_TRUE(c.reported.has_value());
  EXPECT_NEAR(c.reported->pan_deg, 25, 1e-9);
}

// A head that reports its final position while it settles (still MOVING): the steady window
// runs during the settle, so the visit is steady when the head turns idle, not steady_s later.
TEST_F(DaemonPatrolTest, SteadyWindowOverlapsTheSettle) {
  CameraConfig config = cfg_.cameras[0];
  config.timeouts.steady_s = 0.5;
  CameraWorker* worker = StartWorker(nullptr, {.move_ms = 60, .settle_ms = 600}, config);
  const auto sent = drivers::Clock::now();
  StationCapture c = VisitStation(worker);
  ASSERT_TRUE(c.ok()) << c.status << ": " << c.detail;
  EXPECT_GE(c.steady_at - sent, std::chrono::milliseconds(660));  // not before idle
  // Following the settle instead, it would be >= 1160 ms.
  EXPECT_LT(c.steady_at - sent, std::chrono::milliseconds(1060));
}

// A live stream, a frame every 20 ms: the old view (dark) until `switch_at`, then the new one
// (bright); both hold still. Latest() is a frame decoded just now.
class SwitchingStream : public drivers::FrameSource {
 public:
  explicit SwitchingStream(drivers::Clock::time_point switch_at) : switch_at_(switch_at) {}
  const std::string& camera_id() const override { return id_; }
  void Start() override {}
  void Stop() override {}
  std::optional<drivers::Frame> Latest() const override {
    return Make(drivers::Clock::now(), sequence_);
  }
  std::optional<drivers::Frame> FrameAfter(drivers::Clock::time_point t,
                                           std::chrono::milliseconds) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return Make(std::max(drivers::Clock::now(), t + std::chrono::milliseconds(1)), ++sequence_);
  }
  drivers::FrameSourceHealth Health() const override {
    drivers::FrameSourceHealth h;
    h.connected = true;
    h.frames = sequence_;
    h.last_frame_at = drivers::Clock::now();
    return h;
  }
  static constexpr std::uint8_t kOld = 60, kNew = 200;

 private:
  drivers::Frame Make(drivers::Clock::time_point at, std::uint64_t sequence) const {
    drivers::Frame f;
    f.captured_at = at;
    f.sequence = sequence;
    f.image = cv::Mat(90, 160, CV_8UC3, cv::Scalar::all(at < switch_at_ ? kOld : kNew));
    return f;
  }
  std::string id_ = "a";
  drivers::Clock::time_point switch_at_;
  std::uint64_t sequence_ = 0;
};

// The frame decoded during the settle counts as the first of the two agreeing frames: the visit
// measures the first frame after the steady moment instead of waiting for a second one.
TEST_F(DaemonPatrolTest, VisitTakesTheFirstFreshFrameWhenTheViewHeldStill) {
  const auto switch_at = drivers::Clock::now() + std::chrono::milliseconds(30);  // mid-move
  StationCapture c = VisitStation(StartWorker(std::make_unique<SwitchingStream>(switch_at)));
  ASSERT_TRUE(c.ok()) << c.status << ": " << c.detail;
  ASSERT_TRUE(c.frame.has_value());
  EXPECT_GT(c.frame->captured_at, c.steady_at);
  EXPECT_EQ(c.frame->sequence, 1u);
  EXPECT_EQ(c.frame->image.at<cv::Vec3b>(45, 80)[0], SwitchingStream::kNew);
}

// A station at the pose the head is already at: no move, so the old view is the station's view
// and the visit does not wait for a change that cannot come.
TEST_F(DaemonPatrolTest, VisitWithoutAMoveTakesTheFirstFreshFrame) {
  const auto always_new = drivers::Clock::now() - std::chrono::seconds(1);
  CameraWorker* worker = StartWorker(std::make_unique<SwitchingStream>(always_new));
  StationCapture first = VisitStation(worker);
  ASSERT_TRUE(first.ok()) << first.status << ": " << first.detail;
  StationCapture again = VisitStation(worker);
  ASSERT_TRUE(again.ok()) << again.status << ": " << again.detail;
  ASSERT_TRUE(first.frame.has_value() && again.frame.has_value());
  EXPECT_EQ(again.frame->sequence, first.frame->sequence + 1);
}

// A stream so late that after the steady moment it still shows the view from before the move,
// holding still: those frames are not the station's; the visit waits for the new view.
TEST_F(DaemonPatrolTest, VisitDoesNotMeasureTheOldViewDeliveredLate) {
  // Steady at ~110 ms (move 60 + steady 50); the stream shows the old view until 200 ms.
  const auto switch_at = drivers::Clock::now() + std::chrono::milliseconds(200);
  StationCapture c = VisitStation(StartWorker(std::make_unique<SwitchingStream>(switch_at)));
  ASSERT_TRUE(c.ok()) << c.status << ": " << c.detail;
  ASSERT_TRUE(c.frame.has_value());
  EXPECT_LT(c.steady_at, switch_at);  // else the test proves nothing
  EXPECT_EQ(c.frame->image.at<cv::Vec3b>(45, 80)[0], SwitchingStream::kNew)
      << "measured the view from before the move";
}

// A scripted stream, frames every 20 ms: every frame delivered before `fresh_at` still shows
// the move (the view sweeps: each frame darker than the last), later ones the new view
// (bright, constant). Counts Start/Stop.
class ScriptedStream : public drivers::FrameSource {
 public:
  explicit ScriptedStream(drivers::Clock::time_point fresh_at) : fresh_at_(fresh_at) {}
  const std::string& camera_id() const override { return id_; }
  void Start() override { ++starts; }
  void Stop() override { ++stops; }
  std::optional<drivers::Frame> Latest() const override { return last_; }
  std::optional<drivers::Frame> FrameAfter(drivers::Clock::time_point t,
                                           std::chrono::milliseconds) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    drivers::Frame f;
    f.captured_at = std::max(drivers::Clock::now(), t + std::chrono::milliseconds(1));
    const bool fresh = f.captured_at >= fresh_at_;
    const double sweep = 150.0 - 12.0 * static_cast<double>(sequence_ % 10);
    f.image = cv::Mat(90, 160, CV_8UC3, cv::Scalar::all(fresh ? 200.0 : sweep));
    f.sequence = ++sequence_;
    last_ = f;
    return f;
  }
  drivers::FrameSourceHealth Health() const override {
    drivers::FrameSourceHealth h;
    h.connected = true;
    h.frames = sequence_;
    if (last_) h.last_frame_at = last_->captured_at;
    return h;
  }
  std::atomic<int> starts{0}, stops{0};

 private:
  std::string id_ = "a";
  drivers::Clock::time_point fresh_at_;
  std::optional<drivers::Frame> last_;
  std::uint64_t sequence_ = 0;
};

// The first frames after the steady moment may still show the move (stream latency): the visit
// waits until two consecutive frames show the same view.
TEST_F(DaemonPatrolTest, VisitWaitsUntilTheStreamShowsTheNewView) {
  // Steady comes at ~110 ms (move 60 + steady 50); the stream catches up only at 250 ms.
  const auto fresh_at = drivers::Clock::now() + std::chrono::milliseconds(250);
  StationCapture c = VisitStation(StartWorker(std::make_unique<ScriptedStream>(fresh_at)));
  ASSERT_TRUE(c.ok()) << c.status << ": " << c.detail;
  ASSERT_TRUE(c.frame.has_value());
  EXPECT_LT(c.steady_at, fresh_at);  // else the test proves nothing
  EXPECT_EQ(c.frame->image.at<cv::Vec3b>(45, 80)[0], 200) << "measured a frame of the move";
}

// Between patrols the stream is not decoded: paused after the idle time, resumed by a visit.
TEST_F(DaemonPatrolTest, StreamPausesBetweenPatrolsAndResumesForTheNextStation) {
  FakeCameraOptions o;
  o.move_ms = 30;
  FakeCamera cam = MakeFakeCamera("a", o);
  auto stream = std::make_unique<ScriptedStream>(drivers::Clock::now());  // always fresh
  ScriptedStream* counts = stream.get();
  CameraWorker worker(cfg_.cameras[0], std::move(cam.ptz), std::move(stream), &metrics_,
                      [](const CameraEventRecord&) {});
  worker.SetStreamIdleAfter(std::chrono::milliseconds(100));
  worker.Start();
  StationTarget target;
  target.position = drivers::PtzPosition{5, 8, 0.1};
  ASSERT_TRUE(worker.Visit("s0", target, 1.0, 0.0, nullptr).get().ok());
  EXPECT_EQ(counts->starts.load(), 1);
  EXPECT_EQ(counts->stops.load(), 0);  // right after a station: still streaming
  // The pause comes at a health poll (every 5 s).
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(8);
  while (counts->stops.load() == 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(counts->stops.load(), 1);
  target.position = drivers::PtzPosition{15, 8, 0.1};
  StationCapture c = worker.Visit("s1", target, 1.0, 0.0, nullptr).get();
  EXPECT_TRUE(c.ok()) << c.status << ": " << c.detail;
  EXPECT_TRUE(c.frame.has_value());
  EXPECT_EQ(counts->starts.load(), 2);
  worker.Stop();
}

// Records the stations it is given; station s0's measurement waits until a camera has taken a
// later frame, which happens only if the cameras move on while a station is being measured.
class OverlapMeasurer : public StationMeasurer {
 public:
  explicit OverlapMeasurer(CameraWorker* watched) : watched_(watched) {}
  class Patrol : public PatrolMeasurement {
   public:
    explicit Patrol(OverlapMeasurer* m) : m_(m) {}
    std::vector<CameraObservationStats> AddStation(const StationObservations& st) override {
      m_->order.push_back(st.station);
      if (st.station == "s0" && !st.captures.empty() && st.captures[0].frame) {
        const auto mine = st.captures[0].frame->captured_at;
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        while (std::chrono::steady_clock::now() < deadline) {
          auto last = m_->watched_->View().last_frame_at;
          if (last && *last > mine) {
            m_->overlapped = true;
            break;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
      }
      return {};
    }
    IceMeasurement Finish() override {
      IceMeasurement m;
      m.method = "fixed";
      m.coverage = 1.0;
      m.area_m2 = 1.0;
      return m;
    }

   private:
    OverlapMeasurer* m_;
  };
  std::unique_ptr<PatrolMeasurement> Begin(const Config&) override {
    return std::make_unique<Patrol>(this);
  }
  std::vector<std::string> order;
  bool overlapped = false;

 private:
  CameraWorker* watched_;
};

TEST_F(DaemonPatrolTest, StationIsMeasuredWhileTheCamerasMoveOn) {
  auto workers = Workers(-1);
  OverlapMeasurer measurer(workers.at("a"));
  PatrolRunner runner(store_.get(), &metrics_, &measurer);
  auto out = runner.Run(cfg_, cfg_.patrols[0], workers, "test", nullptr);
  EXPECT_EQ(out.status, "ok");
  EXPECT_TRUE(measurer.overlapped) << "station s0 was measured only after the patrol stopped";
  EXPECT_EQ(measurer.order, (std::vector<std::string>{"s0", "s1", "s2"}));
}

// Station s0's measurement blocks until released.
class BlockingMeasurer : public StationMeasurer {
 public:
  class Patrol : public PatrolMeasurement {
   public:
    explicit Patrol(BlockingMeasurer* m) : m_(m) {}
    std::vector<CameraObservationStats> AddStation(const StationObservations& st) override {
      if (st.station == "s0") {
        std::unique_lock lock(m_->mutex);
        m_->cv.wait(lock, [&] { return m_->released; });
      }
      return {};
    }
    IceMeasurement Finish() override {
      IceMeasurement m;
      m.method = "fixed";
      m.coverage = 1.0;
      m.area_m2 = 1.0;
      return m;
    }

   private:
    BlockingMeasurer* m_;
  };
  std::unique_ptr<PatrolMeasurement> Begin(const Config&) override {
    return std::make_unique<Patrol>(this);
  }
  void Release() {
    {
      std::lock_guard lock(mutex);
      released = true;
    }
    cv.notify_all();
  }
  std::mutex mutex;
  std::condition_variable cv;
  bool released = false;
};

// A measurement that falls behind holds the cameras back: with s0 still being measured, s1 is
// captured (its measurement can overlap the next move) but the cameras do not move on to s2,
// so no more than two stations' frames wait in memory.
TEST_F(DaemonPatrolTest, CamerasWaitWhenTheMeasurementFallsBehind) {
  auto workers = Workers(-1);
  BlockingMeasurer measurer;
  PatrolRunner runner(store_.get(), &metrics_, &measurer);
  PatrolOutcome out;
  std::thread patrol([&] { out = runner.Run(cfg_, cfg_.patrols[0], workers, "test", nullptr); });
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // moves take 60 ms
  const auto at = workers.at("a")->View().position;
  ASSERT_TRUE(at.has_value());
  EXPECT_NEAR(at->pan_deg, 10.0, 1e-6) << "camera a should wait at s1 (pan 10), not go on to s2";
  measurer.Release();
  patrol.join();
  EXPECT_EQ(out.status, "ok");
  EXPECT_EQ(out.stations_ok, 3);
}

TEST(DaemonStationPlannerTest, OrdersToKeepTravelShort) {
  std::vector<StationConfig> st(4);
  const double pans[] = {90, 10, 60, 30};
  for (int i = 0; i < 4; ++i) {
    st[i].name = "p" + std::to_string(static_cast<int>(pans[i]));
    st[i].targets["a"].position = drivers::PtzPosition{pans[i], 10, 0};
  }
  auto ordered = OrderStations(st, {{"a", drivers::PtzPosition{0, 10, 0}}});
  std::vector<std::string> names;
  names.reserve(ordered.size());
  for (const auto& s : ordered) names.push_back(s.name);
  EXPECT_EQ(names, (std::vector<std::string>{"p10", "p30", "p60", "p90"}));
}

TEST(DaemonStationPlannerTest, GeneratedStationsAimBothCamerasAtTheSamePoint) {
  Config cfg = TestConfig(fs::temp_directory_path());
  cfg.cameras[0].mapping.pan_zero_azimuth_deg = 5;
  auto st = GenerateStations(cfg.site, cfg.cameras, 0.05, 12);
  ASSERT_FALSE(st.empty());
  EXPECT_LE(st.size(), 12u);
  for (const auto& s : st) {
    const auto& a = *s.targets.at("a").position;
    const auto& b = *s.targets.at("b").position;
    // Rays from each camera at (pan + zero azimuth, depression) meet the water at one point.
    auto ground = [&](const CameraConfig& c, const drivers::PtzPosition& p) {
      double az = (p.pan_deg + c.mapping.pan_zero_azimuth_deg) * M_PI / 180;
      double dist = c.position_enu.z() / std::tan(p.tilt_deg * M_PI / 180);
      return Eigen::Vector2d(c.position_enu.x() + dist * std::sin(az),
                             c.position_enu.y() + dist * std::cos(az));
    };
    EXPECT_LT((ground(cfg.cameras[0], a) - ground(cfg.cameras[1], b)).norm(), 1e-6) << s.name;
    EXPECT_GE(a.zoom, 0.0);  // clamped to the widest angle for near points
    EXPECT_LE(a.zoom, 1.0);
  }
}

TEST(DaemonStationPlannerTest, TheShorePassAddsOneCameraStations) {
  Config cfg = TestConfig(fs::temp_directory_path());
  const auto plain = GenerateStations(cfg.site, cfg.cameras, 0.05, 12);
  const auto with_shore = GenerateStations(cfg.site, cfg.cameras, 0.05, 12, 0.3, 6);
  ASSERT_GT(with_shore.size(), plain.size());
  EXPECT_LE(with_shore.size(), plain.size() + 6);
  std::set<std::string> names;
  int one_camera = 0;
  for (const auto& s : with_shore) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name;
    ASSERT_FALSE(s.targets.empty());
    one_camera += s.targets.size() == 1 ? 1 : 0;
  }
  EXPECT_EQ(one_camera, static_cast<int>(with_shore.size() - plain.size()));
}

}  // namespace
}  // namespace icewatch::daemon
