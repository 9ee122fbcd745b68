// Runs the icewatch binary's geometry subcommands (range, pitch-sensitivity, geo) and checks the
// study's numbers and the bad-input contract (exit 2, message naming the argument).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace {

struct RunResult {
  int exit_code = -1;
  std::string out;  // stdout and stderr merged
};

RunResult Icewatch(const std::string& args) {
  const std::string cmd = std::string(ICEWATCH_BIN_DIR) + "/icewatch " + args + " 2>&1";
  RunResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

nlohmann::json Json(const RunResult& r) {
  EXPECT_EQ(r.exit_code, 0) << r.out;
  return nlohmann::json::parse(r.out);
}

TEST(CliGeometry, RangeMonoStudyFigures) {
  for (const char* model : {"exact", "seed"}) {
    auto j =
        Json(Icewatch(std::string("range mono --height 8.24 --depression 1.679 --model ") + model));
    EXPECT_NEAR(j["ground_distance_m"].get<double>(), 281.11, 0.01) << model;
    j = Json(Icewatch(std::string("range mono --height 8.24 --depression 2.749 --model ") + model));
    EXPECT_NEAR(j["ground_distance_m"].get<double>(), 171.61, 0.01) << model;
  }
}

TEST(CliGeometry, RangeMonoPixel) {
  // Seed convention: v - v0 > 0 above the centre. 100 px above at fy = 1000 on a 10 deg axis.
  const auto j = Json(Icewatch(
      "range mono --height 10 --depression 10 --u 1059.5 --v 639.5 --fx 1000 --model seed"));
  const double angle = (10.0 - std::atan(0.1) * 180 / M_PI) * M_PI / 180;
  EXPECT_NEAR(j["ground_distance_m"].get<double>(), 10 / std::tan(angle), 1e-3);
  EXPECT_NEAR(j["lateral_m"].get<double>(),
              100 * 10 / (std::sqrt(1000.0 * 1000 + 100 * 100) * std::sin(angle)), 1e-3);
  // Exact model (image v down): the same ray is the pixel 100 px above the centre, v = 439.5.
  const auto e =
      Json(Icewatch("range mono --height 10 --depression 10 --u 1059.5 --v 439.5 --fx 1000"));
  EXPECT_NEAR(e["ground_distance_m"].get<double>(), j["ground_distance_m"].get<double>(), 1e-3);
  EXPECT_NEAR(e["lateral_m"].get<double>(), j["lateral_m"].get<double>(), 1e-3);
}

TEST(CliGeometry, RangeStereoDesignExample) {
  // Baseline 150 m, target 300 m out on the midline: alpha = beta = atan(300/75).
  const double a = std::atan2(300.0, 75.0) * 180 / M_PI;
  const auto j = Json(Icewatch("range stereo --baseline 150 --alpha " + std::to_string(a) +
                               " --beta " + std::to_string(a) + " --sigma-deg 0.1"));
  EXPECT_NEAR(j["range_from_first_m"].get<double>(), std::hypot(75.0, 300.0), 1e-3);
  EXPECT_NEAR(j["range_from_second_m"].get<double>(), std::hypot(75.0, 300.0), 1e-3);
  EXPECT_NEAR(j["intersection_angle_deg"].get<double>(), 28.07, 0.01);
  EXPECT_NEAR(j["drms_m"].get<double>(), 1.62, 0.005);
  const auto k = Json(Icewatch("range stereo --baseline 150 --alpha " + std::to_string(a) +
                               " --beta " + std::to_string(a) + " --sigma-deg 0.01"));
  EXPECT_NEAR(k["drms_m"].get<double>(), 0.16, 0.005);
}

TEST(CliGeometry, BadInputExits2NamingTheArgument) {
  struct Case {
    const char* args;
    const char* names;
  };
  for (const Case& c :
       {Case{"range mono --depression 3", "--height"},
        Case{"range mono --height -1 --depression 3", "--height"},
        Case{"range mono --height 8 --depression abc", "--depression"},
        Case{"range mono --height 8 --depression 3 --bogus 1", "--bogus"},
        Case{"range mono --height 8 --depression 3 --v 0 --fx 1000", "horizon"},
        Case{"range stereo --baseline 150 --alpha 60", "--beta"},
        Case{"range stereo --baseline 150 --alpha 100 --beta 85", "--alpha"},
        Case{"range sideways", "sideways"}, Case{"pitch-sensitivity --from 1", "--height"},
        Case{"pitch-sensitivity --height 8 --from 5 --to 2", "--to"},
        Case{"geo enu --lat 46 --lon 9 --h 0 --origin-lat 95 --origin-lon 9 "
             "--origin-h 0",
             "--origin-lat"},
        Case{"geo baseline --lat1 46 --lon1 9 --h1 0 --lat2 46", "--lon2"},
        Case{"geo wgs84 --e 1 --n x --u 0 --origin-lat 46 --origin-lon 9 "
             "--origin-h 0",
             "--n"},
        // Checked before the scenario is read: no benchmark runs.
        Case{"bench accuracy --seeds 1,x", "--seeds 1,x: 'x'"},
        Case{"bench accuracy --seeds 2,2", "seed 2 given twice"},
        Case{"bench accuracy --seed 1 --seeds 1,2", "--seed and --seeds"},
        Case{"bench accuracy --seeds 1,2 --diagnostics /tmp/p", "--diagnostics"},
        Case{"bench accuracy --seeds 1,2 --jobs 0 --quiet", "--jobs must be in 1..64"},
        Case{"bench accuracy --seed 1 --jobs 2 --quiet", "--jobs needs --seeds"},
        Case{"bench accuracy --seeds 1,2 --jobs 2", "--jobs > 1 needs --quiet"},
        Case{"bench accuracy --shore-gsd -0.1", "--shore-gsd must be >= 0"}}) {
    const RunResult r = Icewatch(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.names), std::string::npos) << c.args << "\n" << r.out;
  }
}

TEST(CliGeometry, HelpOnEverySubcommand) {
  for (const char* cmd : {"range", "pitch-sensitivity", "geo"}) {
    const RunResult r = Icewatch(std::string(cmd) + " --help");
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_NE(r.out.find("usage: icewatch"), std::string::npos) << r.out;
  }
}

TEST(CliGeometry, PitchSensitivityCsvAndPng) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("icewatch_cli_geometry_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string csv = (dir / "ps.csv").string(), png = (dir / "ps.png").string();
  const auto j =
      Json(Icewatch("pitch-sensitivity --height 8.24 --from 0.5 --to 30 --step 0.1 "
                    "--csv " +
                    csv + " --png " + png));
  EXPECT_EQ(j["rows"].get<int>(), 296);
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "depression_deg,ground_distance_m,dY_m");
  int rows = 0;
  bool seen = false;
  while (std::getline(f, line)) {
    ++rows;
    double a = 0, y = 0, dy = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &a, &y, &dy), 3) << line;
    EXPECT_GT(dy, 0.0);
    if (std::abs(a - 2.7) < 1e-9) {
      seen = true;
      EXPECT_NEAR(y, 8.24 / std::tan(2.7 * M_PI / 180), 1e-3);
    }
  }
  EXPECT_EQ(rows, 296);
  EXPECT_TRUE(seen);
  EXPECT_GT(std::filesystem::file_size(png), 10000u);
  std::filesystem::remove_all(dir);
}

TEST(CliGeometry, GeoRoundTripAndBaseline) {
  const auto e =
      Json(Icewatch("geo enu --lat 46.501 --lon 9.801 --h 1805 --origin-lat 46.5 "
                    "--origin-lon 9.8 --origin-h 1800"));
  const double east = e["enu"]["e"], north = e["enu"]["n"], up = e["enu"]["u"];
  EXPECT_NEAR(north, 111.193, 0.005);  // (M + h) * 1e-3 deg, see georef_test
  const auto w = Json(Icewatch("geo wgs84 --e " + std::to_string(east) + " --n " +
                               std::to_string(north) + " --u " + std::to_string(up) +
                               " --origin-lat 46.5 --origin-lon 9.8 --origin-h 1800"));
  EXPECT_NEAR(w["wgs84"]["lat"].get<double>(), 46.501, 1e-8);
  EXPECT_NEAR(w["wgs84"]["lon"].get<double>(), 9.801, 1e-8);
  EXPECT_NEAR(w["wgs84"]["h"].get<double>(), 1805.0, 1e-4);
  const auto b =
      Json(Icewatch("geo baseline --lat1 46.5 --lon1 9.8 --h1 1800 --lat2 46.501 "
                    "--lon2 9.801 --h2 1805"));
  EXPECT_NEAR(b["horizontal_m"].get<double>(), std::hypot(east, north), 1e-3);
  EXPECT_NEAR(b["azimuth_deg"].get<double>(), std::atan2(east, north) * 180 / M_PI, 0.01);
  EXPECT_LT(b["geodesic_m"].get<double>(), b["horizontal_m"].get<double>());
}

// Seeds run in parallel give the sequential run's figures (a cheap run: mono, the first two
// epochs, a coarse patrol).
TEST(CliGeometry, BenchSeedsInParallelMatchTheSequentialRun) {
  const std::string base =
      "bench accuracy --scenario " + std::string(ICEWATCH_SHARED_DIR) +
      "/scenarios/reservoir-a.json --method mono --epochs 2 --gsd 0.3 --cell 0.5 "
      "--keyframes 1 --shore-gsd 0 --quiet --seeds 1,2";
  const RunResult one = Icewatch(base + " --jobs 1");
  const RunResult two = Icewatch(base + " --jobs 2");
  ASSERT_EQ(one.exit_code, 0) << one.out;
  ASSERT_EQ(two.exit_code, 0) << two.out;
  // The seeds table (after the last per-seed table): area / RMSE per epoch and seed, no times.
  auto summary = [](const std::string& out) { return out.substr(out.rfind("\nfrom ")); };
  EXPECT_EQ(summary(one.out), summary(two.out));
  EXPECT_NE(summary(one.out).find("2026-12-05"), std::string::npos) << one.out;
  EXPECT_NE(one.out.find("seed 2\n"), std::string::npos);
}

}  // namespace
