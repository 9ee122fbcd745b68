#include "bench/daemon_season.h"

#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace icewatch::bench {
namespace {

// A scenario file that exists (its content is not read by the parser).
std::string ScenarioFile() {
  const std::string path = ::testing::TempDir() + "/daemon_season_test_scenario.json";
  std::ofstream(path) << "{}\n";
  return path;
}

std::string ErrorOf(const std::vector<std::string>& args) {
  try {
    ParseDaemonSeasonArgs(args, ScenarioFile());
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(DaemonSeasonArgsTest, ParsesTheOptions) {
  const DaemonSeasonOptions o = ParseDaemonSeasonArgs(
      {"--epochs", "2-4", "--seeds", "1,3", "--fps", "5", "--json", "x.json", "--no-shore-pass"},
      ScenarioFile());
  EXPECT_EQ(o.scenario, ScenarioFile());
  EXPECT_EQ(o.epochs, "2-4");
  EXPECT_EQ(o.seeds, (std::vector<unsigned>{1, 3}));
  EXPECT_EQ(o.fps, 5);
  EXPECT_EQ(o.json_out, "x.json");
  EXPECT_FALSE(o.shore_pass);
  EXPECT_TRUE(o.declare_open_water);
  EXPECT_FALSE(
      ParseDaemonSeasonArgs({"--no-open-water-declaration"}, ScenarioFile()).declare_open_water);
  EXPECT_EQ(ParseDaemonSeasonArgs({"--scenario", ScenarioFile()}, "").scenario, ScenarioFile());
  EXPECT_EQ(ErrorOf({"--scenario", "/nonexistent/b.json"}),
            "--scenario: /nonexistent/b.json: no such file");
}

TEST(DaemonSeasonArgsTest, EachErrorNamesItsOption) {
  EXPECT_EQ(ErrorOf({"--fps", "0"}).rfind("--fps:", 0), 0u) << ErrorOf({"--fps", "0"});
  EXPECT_EQ(ErrorOf({"--fps", "ten"}).rfind("--fps:", 0), 0u);
  EXPECT_EQ(ErrorOf({"--epochs", "x"}).rfind("--epochs:", 0), 0u);
  EXPECT_EQ(ErrorOf({"--epochs", "4-2"}).rfind("--epochs:", 0), 0u);
  EXPECT_EQ(ErrorOf({"--epochs", "0"}).rfind("--epochs:", 0), 0u);
  EXPECT_EQ(ErrorOf({"--seeds", "1,1"}).rfind("--seeds:", 0), 0u);
  EXPECT_EQ(ErrorOf({"--seeds", "a"}).rfind("--seeds:", 0), 0u);
  EXPECT_EQ(ErrorOf({"--between-s", "-1"}).rfind("--between-s:", 0), 0u);
  EXPECT_EQ(ErrorOf({"--json"}), "--json: needs a value");
  EXPECT_EQ(ErrorOf({"--epoch", "3"}), "--epoch: unknown option");
  try {
    ParseDaemonSeasonArgs({}, "");
    ADD_FAILURE() << "no scenario accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--scenario: missing");
  }
}

TEST(DaemonSeasonArgsTest, EpochSpecsSelectInTimeOrder) {
  EXPECT_EQ(SelectEpochs("all", 3), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(SelectEpochs("2", 6), (std::vector<int>{0, 1}));
  EXPECT_EQ(SelectEpochs("9", 3), (std::vector<int>{0, 1, 2})) << "the first N, at most all";
  EXPECT_EQ(SelectEpochs("4-4", 6), (std::vector<int>{3}));
  EXPECT_EQ(SelectEpochs("5,2-3", 6), (std::vector<int>{1, 2, 4}));
  EXPECT_THROW(SelectEpochs("3-7", 6), std::invalid_argument);
  EXPECT_THROW(SelectEpochs("2,2", 6), std::invalid_argument);
}

// A 100 x 100 m reservoir; the truth's ice is its western half (x < 50).
EnuRing2 Square(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

TEST(CompareWithTruthTest, SplitsTheDifferenceByDistanceToTheTrueEdge) {
  const EnuRing2 reservoir = Square(0, 0, 100, 100);
  const std::vector<EnuPolygon2> truth = {{Square(0, 0, 50, 100)}};
  // Served: the edge 0.5 m too far east (false ice at the edge), a 4 x 4 m floe 20 m out in the
  // water (far), and a 3 x 3 m hole 20 m inside the ice (missed, far).
  const std::vector<EnuPolygon2> served = {{Square(0, 0, 50.5, 100), Square(20, 40, 23, 43)},
                                           {Square(70, 40, 74, 44)}};
  const TruthSplit s = CompareWithTruth(served, truth, reservoir, 0.1);
  EXPECT_NEAR(s.truth_m2, 5000.0, 40.0);  // the rasteriser takes the boundary pixels in
  EXPECT_NEAR(s.truth_edge_length_m, 100.0 * M_PI / 4.0, 3.0);
  // The strip along the edge, less its ends in the 2 m shore strip.
  EXPECT_NEAR(s.false_edge_m2, 0.5 * 96.0, 3.0);
  EXPECT_NEAR(s.false_shore_m2, 0.5 * 4.0, 1.0);
  EXPECT_NEAR(s.false_far_m2, 16.0, 1.5);
  EXPECT_NEAR(s.missed_far_m2, 9.0, 1.0);
  EXPECT_NEAR(s.missed_edge_m2 + s.missed_near_m2 + s.false_near_m2, 0.0, 0.5);
  // Served exactly as the truth: nothing differs.
  const TruthSplit same = CompareWithTruth(truth, truth, reservoir, 0.1);
  EXPECT_DOUBLE_EQ(same.false_edge_m2 + same.missed_edge_m2 + same.false_far_m2, 0.0);
  EXPECT_THROW(CompareWithTruth(truth, truth, {}, 0.1), std::invalid_argument);
}

DaemonEpochRow Row(double error, double sigma) {
  DaemonEpochRow r;
  r.error_m2 = error;
  r.error_pct = error / 1000.0;
  r.sigma_m2 = sigma;
  r.patrol_s = 12;
  r.bound_s = 10;
  r.rss_peak_mb = 150;
  r.rss_between_mb = 120;
  return r;
}

TEST(DaemonSeasonSummaryTest, ChecksTheIssuesTargets) {
  // Errors 10, -20, 300 m2 (0.01, 0.02, 0.3 %): the median 0.02 %, the max 0.3 %.
  std::vector<DaemonEpochRow> rows = {Row(10, 10), Row(-20, 15), Row(300, 100)};
  DaemonSeasonSummary s = Summarise(rows);
  EXPECT_EQ(s.within_2_sigma, 2);  // 300 > 2 x 100
  EXPECT_FALSE(s.sigma_ok);
  EXPECT_NEAR(s.max_abs_error_pct, 0.3, 1e-12);
  EXPECT_NEAR(s.median_abs_error_pct, 0.02, 1e-12);
  EXPECT_TRUE(s.accuracy_ok);
  EXPECT_TRUE(s.patrol_ok);  // 1.2x
  EXPECT_TRUE(s.rss_ok);
  rows[2].sigma_m2 = 150;
  EXPECT_TRUE(Summarise(rows).sigma_ok);
  // A sigma far above the errors is not useful.
  for (auto& r : rows) r.sigma_m2 = 2000;
  EXPECT_FALSE(Summarise(rows).sigma_ok);
  rows[0].rss_between_mb = 201;
  EXPECT_FALSE(Summarise(rows).rss_ok);
  rows[0].error_pct = 0.31;
  EXPECT_FALSE(Summarise(rows).accuracy_ok);
}

// A patrol served as open water on the operator's word (sigma 0) counts for the accuracy but
// not for the sigma check, which is about the estimated sigmas.
TEST(DaemonSeasonSummaryTest, ADeclaredPatrolIsLeftOutOfTheSigmaCheck) {
  std::vector<DaemonEpochRow> rows = {Row(10, 10), Row(-20, 15), Row(300, 100)};
  DaemonEpochRow declared = Row(0, 0);
  declared.declared = true;
  rows.push_back(declared);
  const DaemonSeasonSummary s = Summarise(rows);
  EXPECT_EQ(s.cases, 4);
  EXPECT_EQ(s.sigma_cases, 3);
  EXPECT_EQ(s.within_2_sigma, 2);
  EXPECT_NEAR(s.rms_error_m2, std::sqrt((100.0 + 400.0 + 90000.0) / 3.0), 1e-9);
  EXPECT_NEAR(s.median_abs_error_pct, 0.015, 1e-12) << "the declared 0 % is in the accuracy";
  EXPECT_NE(RowLine(declared).find("decl"), std::string::npos);
  EXPECT_FALSE(Summarise({declared}).sigma_ok) << "nothing measured: nothing to check";
}

}  // namespace
}  // namespace icewatch::bench
