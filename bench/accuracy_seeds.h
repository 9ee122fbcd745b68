// The accuracy benchmark over several seeds of the simulated cameras' noise. One seed's figures
// move by ~0.1 m of edge RMSE and several tenths of a percent of area from the noise alone
// (ACCURACY_NOTES finding 14), so a change is judged on the spread, not on one run.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/accuracy.h"

namespace icewatch::bench {

struct SeededReport {
  unsigned seed = 0;
  AccuracyReport report;
};

struct SeedsSummary {
  double worst_area_error_pct = 0.0;  // max over seeds of each run's max area error
  unsigned worst_area_seed = 0;
  double median_of_median_rmse_m = 0.0;  // median over seeds of each run's median edge RMSE
  double worst_median_rmse_m = 0.0;
};

// Throws std::invalid_argument if `runs` is empty or the runs' epochs differ.
SeedsSummary SummarizeSeeds(const std::vector<SeededReport>& runs);

// Per epoch and seed: area error (% of the reservoir) / edge RMSE, the worst over the seeds,
// then each run's max area error and median RMSE.
std::string SeedsTable(const std::vector<SeededReport>& runs);

// {"scenario", "method", "seeds": [...], "runs": [AccuracyJson per seed], "summary":
// {"max_area_error_pct_of_reservoir", "worst_seed", "median_edge_rmse_m" (median over seeds),
// "worst_median_edge_rmse_m"}}
nlohmann::json SeedsJson(const std::vector<SeededReport>& runs);

}  // namespace icewatch::bench
