#include "bench/accuracy_seeds.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace icewatch::bench {

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void CheckRuns(const std::vector<SeededReport>& runs) {
  if (runs.empty()) throw std::invalid_argument("SummarizeSeeds: no runs");
  const auto& first = runs.front().report.frames;
  for (const auto& r : runs) {
    const auto& f = r.report.frames;
    bool same = f.size() == first.size();
    for (std::size_t k = 0; same && k < f.size(); ++k) same = f[k].from == first[k].from;
    if (!same) {
      throw std::invalid_argument("SummarizeSeeds: seed " + std::to_string(r.seed) +
                                  " scored other epochs than seed " +
                                  std::to_string(runs.front().seed));
    }
  }
}

}  // namespace

SeedsSummary SummarizeSeeds(const std::vector<SeededReport>& runs) {
  CheckRuns(runs);
  SeedsSummary s;
  std::vector<double> medians;
  s.worst_area_seed = runs.front().seed;
  for (const auto& r : runs) {
    if (r.report.max_area_error_pct_of_reservoir > s.worst_area_error_pct) {
      s.worst_area_error_pct = r.report.max_area_error_pct_of_reservoir;
      s.worst_area_seed = r.seed;
    }
    medians.push_back(r.report.median_edge_rmse_m);
    s.worst_median_rmse_m = std::max(s.worst_median_rmse_m, r.report.median_edge_rmse_m);
  }
  s.median_of_median_rmse_m = Median(medians);
  return s;
}

std::string SeedsTable(const std::vector<SeededReport>& runs) {
  const SeedsSummary s = SummarizeSeeds(runs);
  const AccuracyReport& first = runs.front().report;
  std::string out;
  char buf[160];
  std::snprintf(buf, sizeof(buf),
                "scenario %s, method %s, %zu seeds: area error %% / edge RMSE m\n",
                first.scenario.c_str(), first.method.c_str(), runs.size());
  out += buf;
  std::snprintf(buf, sizeof(buf), "%-22s", "from");
  out += buf;
  for (const auto& r : runs) {
    std::snprintf(buf, sizeof(buf), " %15s", ("seed " + std::to_string(r.seed)).c_str());
    out += buf;
  }
  out += "           worst\n";
  for (std::size_t k = 0; k < first.frames.size(); ++k) {
    std::snprintf(buf, sizeof(buf), "%-22s", first.frames[k].from.c_str());
    out += buf;
    double worst_pct = 0.0, worst_rmse = 0.0;
    for (const auto& r : runs) {
      const FrameScore& f = r.report.frames[k];
      const double pct = 100.0 * f.area_abs_error_m2 / r.report.reservoir_area_m2;
      worst_pct = std::max(worst_pct, pct);
      worst_rmse = std::max(worst_rmse, f.edge_rmse_m);
      std::snprintf(buf, sizeof(buf), " %6.3f / %6.3f", pct, f.edge_rmse_m);
      out += buf;
    }
    std::snprintf(buf, sizeof(buf), " %6.3f / %6.3f\n", worst_pct, worst_rmse);
    out += buf;
  }
  // One summary row: the label, then one figure per seed.
  const auto seed_row = [&](const char* label, double AccuracyReport::*figure) {
    std::snprintf(buf, sizeof(buf), "%-22s", label);
    out += buf;
    for (const auto& r : runs) {
      std::snprintf(buf, sizeof(buf), " %15.3f", r.report.*figure);
      out += buf;
    }
  };
  seed_row("max area error %", &AccuracyReport::max_area_error_pct_of_reservoir);
  std::snprintf(buf, sizeof(buf), " %15.3f (seed %u)\n", s.worst_area_error_pct, s.worst_area_seed);
  out += buf;
  seed_row("median edge RMSE m", &AccuracyReport::median_edge_rmse_m);
  std::snprintf(buf, sizeof(buf), " %15.3f (median over seeds; worst %.3f)\n",
                s.median_of_median_rmse_m, s.worst_median_rmse_m);
  out += buf;
  return out;
}

nlohmann::json SeedsJson(const std::vector<SeededReport>& runs) {
  const SeedsSummary s = SummarizeSeeds(runs);
  nlohmann::json seeds = nlohmann::json::array(), reports = nlohmann::json::array();
  for (const auto& r : runs) {
    seeds.push_back(r.seed);
    nlohmann::json j = AccuracyJson(r.report);
    j["seed"] = r.seed;
    reports.push_back(std::move(j));
  }
  return {{"scenario", runs.front().report.scenario},
          {"method", runs.front().report.method},
          {"seeds", seeds},
          {"runs", reports},
          {"summary",
           {{"max_area_error_pct_of_reservoir", s.worst_area_error_pct},
            {"worst_seed", s.worst_area_seed},
            {"median_edge_rmse_m", s.median_of_median_rmse_m},
            {"worst_median_edge_rmse_m", s.worst_median_rmse_m}}}};
}

}  // namespace icewatch::bench
