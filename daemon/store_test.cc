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

AppearanceRecord SampleAppearance(const std::string& station, const std::string& camera,
                                  std::int64_t declaration) {
  AppearanceRecord a;
  a.station = station;
  a.camera_id = camera;
  a.stats_json = R"({"pixels":120000,"l":41.5,"l_spread":3.25,"a":-2.5,"b":-6.0,"texture":1.75})";
  a.frames = 3;
  a.recorded = FromUnixMs(1'790'000'000'000);
  a.updated = FromUnixMs(1'790'000'600'000);
  a.patrol = "hourly";
  a.declaration_id = declaration;
  a.reported = {-31.5, 2.25, 0.62};
  return a;
}

OpenWaterDeclaration Declaration(Clock::time_point t, int patrols, double hours = 24) {
  OpenWaterDeclaration d;
  d.declared = t;
  d.expires = t + std::chrono::milliseconds(static_cast<std::int64_t>(hours * 3.6e6));
  d.patrols = patrols;
  d.note = "after commissioning";
  return d;
}

// Declarations: active until their patrols are done, they expire or a newer one supersedes
// them; a patrol's references are written only under an active declaration, and it counts.
TEST(DaemonStoreTest, OpenWaterDeclarationsGateTheAppearanceReferences) {
  Store store(TempDb("open_water.db"));
  const Clock::time_point t0 = FromUnixMs(1'790'000'000'000);
  EXPECT_FALSE(store.ActiveOpenWater(t0).has_value()) << "nothing declared yet";
  EXPECT_FALSE(store.PutOpenWaterPatrol(1, t0, {SampleAppearance("s01", "cam-west", 1)}))
      << "no declaration, nothing recorded";
  EXPECT_TRUE(store.AppearanceList().empty());

  const std::int64_t id = store.DeclareOpenWater(Declaration(t0, 2));
  auto active = store.ActiveOpenWater(t0 + std::chrono::minutes(5));
  ASSERT_TRUE(active.has_value());
  EXPECT_EQ(active->id, id);
  EXPECT_EQ(active->patrols, 2);
  EXPECT_EQ(active->patrols_done, 0);
  EXPECT_EQ(active->note, "after commissioning");
  EXPECT_FALSE(store.ActiveOpenWater(t0 + std::chrono::hours(25)).has_value()) << "expired";
  EXPECT_FALSE(store.PutOpenWaterPatrol(id, t0 + std::chrono::hours(25),
                                        {SampleAppearance("s01", "cam-west", id)}))
      << "an expired declaration records nothing";

  const std::int64_t run = store.BeginPatrolRun("hourly", "api", t0);
  auto running = store.RunningPatrolRun();
  ASSERT_TRUE(running.has_value());
  EXPECT_EQ(running->first, run);
  EXPECT_EQ(running->second, "hourly");
  AppearanceRecord west = SampleAppearance("s01", "cam-west", id);
  west.patrol_run_id = run;
  ASSERT_TRUE(store.PutOpenWaterPatrol(id, t0, {west, SampleAppearance("s01", "cam-east", id)}));
  EXPECT_EQ(store.ActiveOpenWater(t0)->patrols_done, 1) << "one of two patrols done";
  west.frames = 4;
  west.stats_json = R"({"pixels":160000,"l":42,"l_spread":3,"a":-2,"b":-5.5,"texture":1.5})";
  ASSERT_TRUE(store.PutOpenWaterPatrol(id, t0, {west}));
  EXPECT_FALSE(store.ActiveOpenWater(t0).has_value()) << "its two patrols are done";
  EXPECT_FALSE(store.PutOpenWaterPatrol(id, t0, {west})) << "a done declaration records nothing";

  const auto list = store.AppearanceList();
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].camera_id, "cam-east");  // ordered by station, camera
  EXPECT_FALSE(list[0].patrol_run_id.has_value());
  const AppearanceRecord& w = list[1];
  EXPECT_EQ(w.frames, 4) << "the second patrol replaced the row";
  EXPECT_EQ(w.stats_json, west.stats_json);
  EXPECT_EQ(*w.patrol_run_id, run);
  EXPECT_EQ(*w.declaration_id, id);
  EXPECT_EQ(w.patrol, "hourly");
  EXPECT_EQ(w.recorded, west.recorded);
  EXPECT_EQ(w.updated, west.updated);
  EXPECT_DOUBLE_EQ(w.reported.tilt_deg, 2.25);

  // A newer declaration supersedes an older one; a reset closes the active one and forgets the
  // references, but not the keyframes and rolls.
  const std::int64_t a = store.DeclareOpenWater(Declaration(t0, 1));
  const std::int64_t b = store.DeclareOpenWater(Declaration(t0, 3));
  EXPECT_EQ(store.ActiveOpenWater(t0)->id, b);
  EXPECT_FALSE(store.PutOpenWaterPatrol(a, t0, {west})) << "superseded";
  ReferenceRecord key;
  key.station = "s01";
  key.camera_id = "cam-west";
  key.image = {1};
  key.land = {2};
  store.PutReference(key);
  EXPECT_EQ(store.DeleteAppearance(), std::make_pair(2, 1));
  EXPECT_TRUE(store.AppearanceList().empty());
  EXPECT_FALSE(store.ActiveOpenWater(t0).has_value());
  EXPECT_FALSE(store.PutOpenWaterPatrol(b, t0, {west})) << "reset";
  EXPECT_EQ(store.ReferenceList().size(), 1u) << "keyframes are not open-water references";
}

// What a declared patrol wrote is there after a restart (the store closed and opened again).
TEST(DaemonStoreTest, AppearanceReferencesSurviveARestart) {
  const std::string path = TempDb("appearance_restart.db");
  const Clock::time_point t0 = FromUnixMs(1'790'000'000'000);
  std::int64_t id = 0;
  {
    Store store(path);
    id = store.DeclareOpenWater(Declaration(t0, 2));
    ASSERT_TRUE(store.PutOpenWaterPatrol(id, t0, {SampleAppearance("s07", "cam-west", id)}));
  }
  Store store(path);
  const auto list = store.AppearanceList();
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].station, "s07");
  EXPECT_EQ(list[0].stats_json, SampleAppearance("s07", "cam-west", id).stats_json);
  EXPECT_EQ(list[0].frames, 3);
  EXPECT_DOUBLE_EQ(list[0].reported.zoom, 0.62);
  auto active = store.ActiveOpenWater(t0);
  ASSERT_TRUE(active.has_value()) << "the declaration's second patrol is still to come";
  EXPECT_EQ(active->patrols_done, 1);
  EXPECT_EQ(store.IntegrityCheck(), "ok");
}

// A database of schema 3 (keyframes, rolls and the unobserved split, before the appearance
// references) migrates to the current schema with its rows kept, and the new tables work.
TEST(DaemonStoreTest, MigratesASchemaThreeFile) {
  const std::string path = TempDb("v3.db");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    for (int v = 0; v < 3; ++v) {
      ASSERT_EQ(sqlite3_exec(db, StoreMigrations().at(v), nullptr, nullptr, nullptr), SQLITE_OK)
          << "migration " << v + 1;
    }
    ASSERT_EQ(sqlite3_exec(
                  db,
                  "PRAGMA user_version=3; INSERT INTO measurements(time, time_ms, patrol, area_m2, "
                  "reservoir_area_m2, coverage, method, quality, stations_ok, stations_total, "
                  "observed_ice_m2, unobserved_area_m2) VALUES('2026-12-05T10:00:00.000Z', "
                  "1796464800000, 'hourly', 35100.5, 61976, 0.99, 'stereo', 'ok', 8, 8, 35000, "
                  "620); INSERT INTO learnt_rolls VALUES('cam-west', 0.12, 1e-4, 6, -0.3, "
                  "'2026-12-05T10:00:00.000Z'); INSERT INTO reference_keyframes(station, "
                  "camera_id, time, time_ms, image_png, land_png, reported_pan_deg, "
                  "reported_tilt_deg, reported_zoom, azimuth_deg, depression_deg, roll_deg, fx, "
                  "fy, cx, cy, absolute_depression_sigma_deg, quality) VALUES('s02', 'cam-east', "
                  "'2026-12-05T10:00:00.000Z', 1796464800000, x'0102', x'03', 10, 2, 0.5, 140, "
                  "2.1, 0, 2000, 2000, 960, 540, 0.01, 0.93)",
                  nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  Store store(path);
  EXPECT_EQ(store.user_version(), Store::SchemaVersion());
  EXPECT_GE(Store::SchemaVersion(), 4);
  auto m = store.Latest();
  ASSERT_TRUE(m.has_value());
  EXPECT_DOUBLE_EQ(*m->area_m2, 35100.5);
  EXPECT_DOUBLE_EQ(*m->unobserved_area_m2, 620.0);
  auto key = store.Reference("s02", "cam-east");
  ASSERT_TRUE(key.has_value());
  EXPECT_EQ(key->image, (std::vector<unsigned char>{1, 2}));
  EXPECT_DOUBLE_EQ(key->quality, 0.93);
  ASSERT_EQ(store.LearntRolls().size(), 1u);
  EXPECT_DOUBLE_EQ(store.LearntRolls()[0].roll_correction_deg, 0.12);
  EXPECT_TRUE(store.AppearanceList().empty());
  const Clock::time_point t0 = FromUnixMs(1'790'000'000'000);
  const std::int64_t id = store.DeclareOpenWater(Declaration(t0, 1));
  ASSERT_TRUE(store.PutOpenWaterPatrol(id, t0, {SampleAppearance("s02", "cam-east", id)}));
  EXPECT_EQ(store.AppearanceList().size(), 1u);
  // Schema 5: the migrated row was measured (no declaration); a patrol served as open water
  // under the declaration reads back with its provenance.
  EXPECT_FALSE(m->open_water_declaration_id.has_value());
  EXPECT_EQ(m->open_water_patrol, 0);
  MeasurementRecord declared = *m;
  declared.time = t0 + std::chrono::hours(1);
  declared.area_m2 = 0.0;
  declared.method = "declared-open-water";
  declared.open_water_declaration_id = id;
  declared.open_water_patrol = 1;
  const std::int64_t mid = store.InsertMeasurement(declared, "{}", {});
  const auto back = store.Measurement(mid);
  ASSERT_TRUE(back.has_value());
  ASSERT_TRUE(back->open_water_declaration_id.has_value());
  EXPECT_EQ(*back->open_water_declaration_id, id);
  EXPECT_EQ(back->open_water_patrol, 1);
  EXPECT_EQ(back->open_water_patrols, 1);
  EXPECT_EQ(back->open_water_note, Declaration(t0, 1).note);
  ASSERT_TRUE(back->open_water_declared.has_value());
  EXPECT_EQ(ToUnixMs(*back->open_water_declared), ToUnixMs(t0));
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
