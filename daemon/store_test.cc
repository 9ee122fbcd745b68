#include "daemon/store.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "daemon/store_migrations.h"

namespace icewatch::daemon {
namespace {

namespace fs = std::filesystem;

std::string TempDb(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("icewatch_store_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  fs::path p = dir / name;
  fs::remove(p);
  fs::remove(p.string() + "-wal");
  fs::remove(p.string() + "-shm");
  return p.string();
}

MeasurementRecord Sample(int i) {
  MeasurementRecord m;
  m.time = FromUnixMs(1'765'000'000'000 + i * 60'000LL);
  m.patrol = "hourly";
  m.area_m2 = 1000.0 + i;
  m.area_sigma_m2 = 12.5;
  m.ice_fraction = (1000.0 + i) / 60000.0;
  m.reservoir_area_m2 = 60000.0;
  m.coverage = 0.9;
  m.method = "stereo";
  m.quality = "ok";
  m.stations_ok = 4;
  m.stations_total = 4;
  return m;
}

TEST(DaemonStoreTest, MigratesAndRoundTrips) {
  std::string path = TempDb("roundtrip.db");
  std::int64_t id = 0;
  {
    Store store(path);
    EXPECT_EQ(store.user_version(), Store::SchemaVersion());
    EXPECT_FALSE(store.Latest().has_value());
    std::int64_t run = store.BeginPatrolRun("hourly", "api", FromUnixMs(1'765'000'000'000));
    MeasurementRecord m = Sample(3);
    m.patrol_run_id = run;
    ObservationRecord o;
    o.camera_id = "cam-west";
    o.station = "s1";
    o.status = "ok";
    o.time = m.time;
    o.reported = drivers::PtzPosition{10.5, 20.25, 0.1};
    o.overlay_file = "/tmp/x.jpg";
    id = store.InsertMeasurement(m, R"({"type":"FeatureCollection","features":[]})", {o});
    PatrolRunRecord r;
    r.id = run;
    r.status = "ok";
    r.stations_ok = 4;
    r.finished = m.time;
    r.duration_s = 42.0;
    store.FinishPatrolRun(r);
    store.InsertCameraEvent({m.time, "cam-west", "offline", "timeout"});
  }
  Store store(path);  // reopen: migrations are idempotent
  auto latest = store.Latest();
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->id, id);
  EXPECT_DOUBLE_EQ(*latest->area_m2, 1003.0);
  EXPECT_EQ(FormatIso(latest->time), "2025-12-06T05:49:40.000Z");
  auto obs = store.Observations(id);
  ASSERT_EQ(obs.size(), 1u);
  EXPECT_DOUBLE_EQ(obs[0].reported->tilt_deg, 20.25);
  EXPECT_FALSE(obs[0].refined.has_value());
  EXPECT_EQ(store.LastRun("hourly")->status, "ok");
  EXPECT_EQ(store.CameraEvents("cam-west", 10).size(), 1u);
  EXPECT_EQ(*store.Boundary(id), R"({"type":"FeatureCollection","features":[]})");
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

TEST(DaemonStoreTest, ReferencesAndLearntRollsRoundTripAndAreForgotten) {
  const std::string path = TempDb("references.db");
  ReferenceRecord r;
  r.station = "s04";
  r.camera_id = "cam-east";
  r.time = FromUnixMs(1'765'000'000'000);
  r.image = {0x89, 'P', 'N', 'G', 0, 1, 2};
  r.land = {7, 0, 7};
  r.reported = {-31.5, 2.25, 0.62};
  r.azimuth_deg = 148.5;
  r.depression_deg = 2.375;
  r.roll_deg = -0.0625;
  r.reported_azimuth_deg = 148.25;
  r.fx = 21000;
  r.fy = 21001;
  r.cx = 959.5;
  r.cy = 539.5;
  r.absolute_depression_sigma_deg = 0.01;
  r.quality = 1.0;
  r.calibration = R"({"mount":{}})";
  {
    Store store(path);
    store.PutReference(r);
    store.PutLearntRoll({"cam-east", 0.15, 2e-4, 4, -0.27, r.time});
    store.PutLearntRoll({"cam-east", 0.14, 1e-4, 5, -0.27, r.time});  // replaces
    store.UpdateReferenceQuality("s04", "cam-east", 0.71, 1);
  }
  Store store(path);
  auto back = store.Reference("s04", "cam-east");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->image, r.image);
  EXPECT_EQ(back->land, r.land);
  EXPECT_DOUBLE_EQ(back->reported.zoom, 0.62);
  EXPECT_DOUBLE_EQ(back->roll_deg, -0.0625);
  EXPECT_DOUBLE_EQ(*back->reported_azimuth_deg, 148.25);
  EXPECT_FALSE(back->reported_roll_deg.has_value());
  EXPECT_DOUBLE_EQ(back->fy, 21001);
  EXPECT_DOUBLE_EQ(back->quality, 0.71);
  EXPECT_EQ(back->poor_patrols, 1);
  EXPECT_EQ(back->calibration, r.calibration);
  EXPECT_EQ(back->time, r.time);
  EXPECT_FALSE(store.Reference("s04", "cam-west").has_value());
  auto list = store.ReferenceList();
  ASSERT_EQ(list.size(), 1u);
  EXPECT_TRUE(list[0].image.empty()) << "the listing carries no pixels";
  auto rolls = store.LearntRolls();
  ASSERT_EQ(rolls.size(), 1u);
  EXPECT_DOUBLE_EQ(rolls[0].roll_correction_deg, 0.14);
  EXPECT_EQ(rolls[0].patrols, 5);
  EXPECT_EQ(store.DeleteLearnt(), std::make_pair(1, 1));
  EXPECT_TRUE(store.ReferenceList().empty());
  EXPECT_TRUE(store.LearntRolls().empty());
}

// A database written by the schema before the references (version 1), with a measurement in
// it, opens at the current version with its rows kept and the new tables usable.
TEST(DaemonStoreTest, MigratesAVersionOneFile) {
  const std::string path = TempDb("v1.db");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, StoreMigrations().at(0), nullptr, nullptr, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "PRAGMA user_version=1; INSERT INTO measurements(time, time_ms, "
                           "patrol, area_m2, reservoir_area_m2, coverage, method, quality, "
                           "stations_ok, stations_total) VALUES('2026-12-05T10:00:00.000Z', "
                           "1796464800000, 'hourly', 777.5, 60000, 0.99, 'stereo', 'ok', 8, 8)",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  Store store(path);
  EXPECT_EQ(store.user_version(), Store::SchemaVersion());
  EXPECT_GE(Store::SchemaVersion(), 2);
  auto m = store.Latest();
  ASSERT_TRUE(m.has_value());
  EXPECT_DOUBLE_EQ(*m->area_m2, 777.5);
  EXPECT_EQ(m->patrol, "hourly");
  ReferenceRecord r;
  r.station = "s1";
  r.camera_id = "cam-west";
  r.image = {1};
  r.land = {2};
  store.PutReference(r);
  EXPECT_EQ(store.ReferenceList().size(), 1u);
  store.PutLearntRoll({"cam-west", 0.01, 1e-4, 1, 0.0, Clock::now()});
  EXPECT_EQ(store.LearntRolls().size(), 1u);
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

TEST(DaemonStoreTest, HistoryFiltersByTimeNewestFirst) {
  Store store(TempDb("history.db"));
  for (int i = 0; i < 10; ++i) store.InsertMeasurement(Sample(i), "{}", {});
  auto all = store.History(std::nullopt, std::nullopt, 100);
  ASSERT_EQ(all.size(), 10u);
  EXPECT_GT(all[0].time, all[1].time);
  auto some = store.History(Sample(2).time, Sample(5).time, 100);
  ASSERT_EQ(some.size(), 4u);
  EXPECT_DOUBLE_EQ(*some.front().area_m2, 1005.0);
  EXPECT_EQ(store.History(std::nullopt, std::nullopt, 3).size(), 3u);
}

TEST(DaemonStoreTest, FullDiskGivesClearErrorAndReadsKeepWorking) {
  Store store(TempDb("full.db"));
  store.InsertMeasurement(Sample(0), "{}", {});
  store.SetMaxPageCount(1);  // below the current size: every growth fails
  std::string big(64 * 1024, 'x');
  bool threw = false;
  try {
    for (int i = 1; i < 100; ++i) store.InsertMeasurement(Sample(i), big, {});
  } catch (const StoreError& e) {
    threw = true;
    EXPECT_TRUE(e.disk_full()) << e.what();
    EXPECT_NE(std::string(e.what()).find("full"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(threw);
  ASSERT_TRUE(store.Latest().has_value());  // reads keep working
  EXPECT_EQ(store.MeasurementCount(), 1);
  EXPECT_TRUE(store.Ping());
}

TEST(DaemonStoreTest, RefusesNewerSchema) {
  std::string path = TempDb("newer.db");
  { Store store(path); }
  // Bump the version behind the store's back, as a newer icewatchd would.
  std::string cmd = "sqlite3 " + path + " 'PRAGMA user_version=99'";
  if (std::system(cmd.c_str()) != 0) GTEST_SKIP() << "sqlite3 CLI not available";
  EXPECT_THROW(Store{path}, StoreError);
}

// A child commits measurements in a loop and reports each committed id through a pipe; it is
// killed with SIGKILL at a random moment. Every reported id must survive, intact.
TEST(DaemonStoreTest, KillNineKeepsEveryCommittedRow) {
  std::string path = TempDb("crash.db");
  { Store store(path); }
  std::mt19937 rng(7);
  std::set<std::int64_t> committed;
  for (int round = 0; round < 4; ++round) {
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      close(fds[0]);
      Store store(path);
      for (int i = 0;; ++i) {
        std::int64_t id = store.InsertMeasurement(Sample(i), std::string(2000, 'g'), {});
        if (write(fds[1], &id, sizeof id) != sizeof id) _exit(3);
      }
    }
    close(fds[1]);
    std::uniform_int_distribution<int> ms(50, 400);
    usleep(ms(rng) * 1000);
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status));
    std::int64_t id = 0;
    int before = static_cast<int>(committed.size());
    while (read(fds[0], &id, sizeof id) == sizeof id) committed.insert(id);
    close(fds[0]);
    EXPECT_GT(static_cast<int>(committed.size()), before) << "child committed nothing";
    Store reopened(path);
    EXPECT_EQ(reopened.IntegrityCheck(), "ok");
    for (std::int64_t c : committed) {
      ASSERT_TRUE(reopened.Measurement(c).has_value()) << "lost committed row " << c;
    }
  }
}

}  // namespace
}  // namespace icewatch::daemon
