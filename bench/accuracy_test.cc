#include "bench/accuracy.h"

#include <gtest/gtest.h>

namespace icewatch::bench {
namespace {

// A map whose ice is everything west of e = x0 (soft edge across one cell).
measure::IceMap HalfPlaneMap(double x0, double cell) {
  measure::IceMap map;
  map.cell_m = cell;
  map.raster_origin_en = Eigen::Vector2d(-50, 50);
  const int n = static_cast<int>(100 / cell);
  map.raster = cv::Mat1b(n, n, static_cast<unsigned char>(measure::kCellWater));
  map.ice_probability = cv::Mat1f(n, n, 0.0f);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const double e = map.CellCentre(r, c).x();
      const float p = static_cast<float>(std::clamp(0.5 - (e - x0) / cell, 0.0, 1.0));
      map.ice_probability(r, c) = p;
      map.raster(r, c) = p > 0.5f ? measure::kCellIce : measure::kCellWater;
    }
  }
  return map;
}

TEST(AccuracyScoreTest, EdgeDistanceMatchesAKnownOffset) {
  const measure::Ring2 shore = {{-40, -40}, {40, -40}, {40, 40}, {-40, 40}};
  // Truth ice: west of e = 0.
  const sim::Polygon truth = {{{-60, -60}, {0, -60}, {0, 60}, {-60, 60}}};
  for (double offset : {0.0, 0.3, 1.7}) {
    const EdgeScore s = ScoreEdge(HalfPlaneMap(offset, 0.25), {truth}, shore, 0.5, 1.0);
    ASSERT_GT(s.samples, 100);
    EXPECT_NEAR(s.rmse_m, offset, 0.03) << offset;
    EXPECT_NEAR(s.p95_m, offset, 0.03) << offset;
  }
}

TEST(AccuracyScoreTest, ShoreEdgesAreNotScored) {
  const measure::Ring2 shore = {{-40, -40}, {40, -40}, {40, 40}, {-40, 40}};
  // Ice covering the whole reservoir: its boundary is the shore, no edge to score.
  const sim::Polygon truth = {{{-60, -60}, {60, -60}, {60, 60}, {-60, 60}}};
  EXPECT_EQ(ScoreEdge(HalfPlaneMap(100.0, 0.5), {truth}, shore, 0.5, 1.0).samples, 0);
}

// The whole pipeline on a cheap configuration: open water then the first ice epoch, stereo
// without refinement (registration has its own tests; keyframes cost most of the time). The
// bounds are loose regression guards around today's figures (README/report), not the targets:
// no ice at all would be a 26 % error and fail.
TEST(AccuracyPipelineTest, CheapRunOnReservoirAStaysWithinLooseBounds) {
  const sim::Scenario scenario =
      sim::LoadScenario(std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json");
  AccuracyOptions options;
  options.method = measure::PipelineMethod::kStereo;
  options.max_epochs = 2;
  options.keyframe_captures = 2;
  options.gsd_m = 0.08;
  options.shore_radial_gsd_m = 0.0;  // its frames cost most of a run; the planner tests cover it
  options.calibration.frame_offsets = {{0, 0}, {0.6, 0.5}, {-0.6, -0.5}};
  const AccuracyReport r = RunAccuracy(scenario, options);
  ASSERT_EQ(r.frames.size(), 2u);
  const double reservoir = r.reservoir_area_m2;
  for (const auto& f : r.frames) {
    SCOPED_TRACE(f.from);
    EXPECT_GT(f.coverage, 0.9);
    EXPECT_LT(f.area_abs_error_m2, 0.2 * reservoir);
  }
  EXPECT_LT(r.frames[0].area_m2, 0.01 * reservoir);  // open water: no ice
  EXPECT_GT(r.frames[1].edge_samples, 100);
  EXPECT_LT(r.frames[1].edge_rmse_m, 40.0);
  EXPECT_GT(r.frames[1].edge_ptz_limit_m, 0.0);
  const nlohmann::json j = AccuracyJson(r);
  EXPECT_EQ(j["method"], "stereo");
  EXPECT_EQ(j["frames"].size(), 2u);
  EXPECT_TRUE(j["summary"].contains("median_edge_rmse_m"));
}

}  // namespace
}  // namespace icewatch::bench
