#include "bench/accuracy_seeds.h"

#include <gtest/gtest.h>

namespace icewatch::bench {
namespace {

// A run of two epochs with the given per-epoch area errors (m2 of a 1000 m2 reservoir) and RMSEs.
SeededReport SeedRun(unsigned seed, double err0, double err1, double rmse0, double rmse1) {
  SeededReport r;
  r.seed = seed;
  r.report.scenario = "test";
  r.report.method = "stereo-refined";
  r.report.reservoir_area_m2 = 1000.0;
  for (const auto& [from, err, rmse] : {std::tuple{"2026-12-05T00:00:00Z", err0, rmse0},
                                        std::tuple{"2026-12-20T00:00:00Z", err1, rmse1}}) {
    FrameScore f;
    f.from = from;
    f.area_abs_error_m2 = err;
    f.edge_rmse_m = rmse;
    r.report.frames.push_back(f);
  }
  r.report.max_area_abs_error_m2 = std::max(err0, err1);
  r.report.max_area_error_pct_of_reservoir = 100.0 * std::max(err0, err1) / 1000.0;
  r.report.median_edge_rmse_m = 0.5 * (rmse0 + rmse1);
  return r;
}

TEST(AccuracySeedsTest, SummaryIsTheWorstAreaAndTheMedianOfTheMedians) {
  const std::vector<SeededReport> runs = {SeedRun(1, 2.0, 1.0, 0.4, 0.6),
                                          SeedRun(2, 1.0, 9.0, 0.2, 0.2),
                                          SeedRun(3, 3.0, 0.5, 1.0, 1.2)};
  const SeedsSummary s = SummarizeSeeds(runs);
  EXPECT_DOUBLE_EQ(s.worst_area_error_pct, 0.9);
  EXPECT_EQ(s.worst_area_seed, 2u);
  EXPECT_DOUBLE_EQ(s.median_of_median_rmse_m, 0.5);  // medians 0.5, 0.2, 1.1
  EXPECT_DOUBLE_EQ(s.worst_median_rmse_m, 1.1);
  const std::vector<SeededReport> two = {runs[0], runs[1]};
  EXPECT_DOUBLE_EQ(SummarizeSeeds(two).median_of_median_rmse_m, 0.35);
}

TEST(AccuracySeedsTest, TableAndJsonCarryEverySeed) {
  const std::vector<SeededReport> runs = {SeedRun(1, 2.0, 1.0, 0.4, 0.6),
                                          SeedRun(7, 1.0, 9.0, 0.2, 0.3)};
  const std::string table = SeedsTable(runs);
  EXPECT_NE(table.find("seed 7"), std::string::npos) << table;
  EXPECT_NE(table.find(" 0.900 / "), std::string::npos) << table;  // 9 m2 of 1000 m2
  EXPECT_NE(table.find("(seed 7)"), std::string::npos) << table;
  const nlohmann::json j = SeedsJson(runs);
  EXPECT_EQ(j["seeds"], nlohmann::json::array({1, 7}));
  ASSERT_EQ(j["runs"].size(), 2u);
  EXPECT_EQ(j["runs"][1]["seed"], 7);
  EXPECT_EQ(j["runs"][1]["frames"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["summary"]["max_area_error_pct_of_reservoir"].get<double>(), 0.9);
  EXPECT_EQ(j["summary"]["worst_seed"], 7);
}

TEST(AccuracySeedsTest, RejectsNoRunsAndRunsOverOtherEpochs) {
  EXPECT_THROW(SummarizeSeeds({}), std::invalid_argument);
  std::vector<SeededReport> runs = {SeedRun(1, 1, 1, 1, 1), SeedRun(2, 1, 1, 1, 1)};
  runs[1].report.frames.pop_back();
  try {
    SummarizeSeeds(runs);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("seed 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace icewatch::bench
