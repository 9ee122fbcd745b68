#include "measure/area_uncertainty.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace icewatch::measure {
namespace {

// A map of n x n cells of 1 m (a 2-cell border outside the reservoir), all observed as `fill`,
// with a square of unobserved cells [r0, r0 + k) x [c0, c0 + k).
IceMap MapWithHole(int n, unsigned char fill, int r0, int c0, int k) {
  IceMap map;
  map.cell_m = 1.0;
  map.raster_origin_en = {0.0, static_cast<double>(n)};
  map.raster = cv::Mat1b(n, n, static_cast<unsigned char>(kCellOutside));
  map.raster(cv::Rect(2, 2, n - 4, n - 4)).setTo(fill);
  map.raster(cv::Rect(c0, r0, k, k)).setTo(kCellUnobserved);
  map.reservoir_area_m2 = (n - 4.0) * (n - 4.0);
  map.observed_area_m2 = map.reservoir_area_m2 - k * k;
  return map;
}

TEST(UnobservedEstimateTest, AHoleSurroundedByIceCountsAsIceWithItsSigma) {
  const IceMap map = MapWithHole(20, kCellIce, 8, 8, 3);
  const UnobservedEstimate e = EstimateUnobserved(map, nullptr);
  EXPECT_EQ(e.regions, 1);
  EXPECT_DOUBLE_EQ(e.area_m2, 9.0);
  EXPECT_DOUBLE_EQ(e.ice_m2, 9.0);
  EXPECT_NEAR(e.sigma_m2, 0.15 * 9.0, 1e-9);
  EXPECT_DOUBLE_EQ(e.from_previous_m2, 0.0);
}

TEST(UnobservedEstimateTest, AHoleSurroundedByWaterCountsAsWater) {
  const IceMap map = MapWithHole(20, kCellWater, 8, 8, 3);
  const UnobservedEstimate e = EstimateUnobserved(map, nullptr);
  EXPECT_DOUBLE_EQ(e.ice_m2, 0.0);
  EXPECT_NEAR(e.sigma_m2, 0.15 * 9.0, 1e-9);
}

TEST(UnobservedEstimateTest, AMixedRimGivesItsShareOrThePreviousPatrolsClass) {
  // Ice west of column 10, water east: the hole straddles the edge.
  IceMap map = MapWithHole(20, kCellWater, 8, 8, 4);
  for (int r = 2; r < 18; ++r) {
    for (int c = 2; c < 10; ++c) {
      if (map.raster(r, c) == kCellWater) map.raster(r, c) = kCellIce;
    }
  }
  const UnobservedEstimate mixed = EstimateUnobserved(map, nullptr);
  EXPECT_GT(mixed.ice_m2, 0.3 * 16);
  EXPECT_LT(mixed.ice_m2, 0.7 * 16);
  EXPECT_GT(mixed.sigma_m2, 0.45 * 16) << "a mixed rim knows little";
  // The previous patrol saw the hole's cells, all ice: they take that class.
  IceMap previous = MapWithHole(20, kCellIce, 8, 8, 0);
  const UnobservedEstimate from_prev = EstimateUnobserved(map, &previous);
  EXPECT_DOUBLE_EQ(from_prev.ice_m2, 16.0);
  EXPECT_DOUBLE_EQ(from_prev.from_previous_m2, 16.0);
  EXPECT_NEAR(from_prev.sigma_m2, 0.15 * 16, 1e-9);
  // A previous map of another raster is not used.
  IceMap other = MapWithHole(22, kCellIce, 8, 8, 0);
  EXPECT_DOUBLE_EQ(EstimateUnobserved(map, &other).from_previous_m2, 0.0);
}

TEST(UnobservedEstimateTest, RegionsAddInQuadratureAndFullCoverHasNone) {
  IceMap map = MapWithHole(30, kCellIce, 5, 5, 2);
  map.raster(cv::Rect(20, 20, 2, 2)).setTo(kCellUnobserved);
  map.observed_area_m2 = map.reservoir_area_m2 - 8;
  const UnobservedEstimate e = EstimateUnobserved(map, nullptr);
  EXPECT_EQ(e.regions, 2);
  EXPECT_DOUBLE_EQ(e.ice_m2, 8.0);
  EXPECT_NEAR(e.sigma_m2, std::sqrt(2.0) * 0.15 * 4, 1e-9);
  const IceMap full = MapWithHole(20, kCellIce, 8, 8, 0);
  EXPECT_DOUBLE_EQ(EstimateUnobserved(full, nullptr).area_m2, 0.0);
  EXPECT_DOUBLE_EQ(EstimateUnobserved(full, nullptr).sigma_m2, 0.0);
  UnobservedOptions bad;
  bad.min_sigma_share = 0.7;
  EXPECT_THROW(EstimateUnobserved(full, nullptr, bad), std::invalid_argument);
}

// A disc of ice (radius 10 m, centre (0, 100)) in water, 0.25 m cells, seen by `views`.
IceMap DiscMap() {
  IceMap map;
  map.cell_m = 0.25;
  map.raster_origin_en = {-20.0, 120.0};
  map.raster = cv::Mat1b(160, 160, static_cast<unsigned char>(kCellWater));
  for (int r = 0; r < 160; ++r) {
    for (int c = 0; c < 160; ++c) {
      if ((map.CellCentre(r, c) - Eigen::Vector2d(0, 100)).norm() < 10.0) {
        map.raster(r, c) = kCellIce;
      }
    }
  }
  return map;
}

IceObservation ViewFrom(const Eigen::Vector3d& centre, double bearing_deg) {
  IceObservation o;
  const Eigen::Vector2d d = Eigen::Vector2d(0, 100) - centre.head<2>();
  o.view.center_in_enu = centre;
  o.view.angles = {std::atan2(d.x(), d.y()), std::atan2(centre.z(), d.norm()), 0.0};
  o.view.intrinsics.width = 1920;
  o.view.intrinsics.height = 1080;
  o.view.intrinsics.fx = o.view.intrinsics.fy = 4000.0;
  o.view.intrinsics.cx = 959.5;
  o.view.intrinsics.cy = 539.5;
  o.mask = cv::Mat1b(1080, 1920, static_cast<unsigned char>(1));
  o.error.bearing_deg = bearing_deg;
  o.error.depression_deg = 0.01;
  return o;
}

TEST(AreaUncertaintyTest, TheBoundaryIsMeasuredAndItsSigmaFollowsTheErrorModel) {
  const IceMap map = DiscMap();
  const std::vector<IceObservation> one = {ViewFrom({-60, 0, 10}, 0.01)};
  EdgeUncertaintyOptions whole;
  whole.correlation_length_m = 1000.0;  // one tile: sigmas add linearly
  const AreaUncertainty u = EstimateAreaUncertainty(map, one, 0.0, 3.0, 4.0, whole);
  EXPECT_NEAR(u.edge_length_m, 2 * M_PI * 10.0, 0.03 * 2 * M_PI * 10.0);
  EXPECT_EQ(u.unseen_edge_cells, 0);
  // One camera at ~120 m: its weak radial precision dominates where the edge faces it.
  EXPECT_GT(u.median_normal_sigma_m, 0.02);
  EXPECT_GT(u.edge_sigma_m2, 0.5 * u.median_normal_sigma_m * u.edge_length_m);
  EXPECT_NEAR(u.total_sigma_m2,
              std::sqrt(u.edge_sigma_m2 * u.edge_sigma_m2 + 3.0 * 3.0 + 4.0 * 4.0), 1e-9);
  // A second camera from another side constrains the radial direction: smaller sigma.
  const std::vector<IceObservation> two = {ViewFrom({-60, 0, 10}, 0.01),
                                           ViewFrom({60, 0, 10}, 0.01)};
  const AreaUncertainty u2 = EstimateAreaUncertainty(map, two, 0.0, 0.0, 0.0, whole);
  EXPECT_LT(u2.edge_sigma_m2, 0.8 * u.edge_sigma_m2);
  // Worse pointing, larger sigma; short correlation, errors average: smaller.
  const AreaUncertainty worse =
      EstimateAreaUncertainty(map, {ViewFrom({-60, 0, 10}, 0.1), ViewFrom({60, 0, 10}, 0.1)},
                              0.0, 0.0, 0.0, whole);
  EXPECT_GT(worse.edge_sigma_m2, 2.0 * u2.edge_sigma_m2);
  EdgeUncertaintyOptions tiles;
  tiles.correlation_length_m = 2.0;
  EXPECT_LT(EstimateAreaUncertainty(map, two, 0.0, 0.0, 0.0, tiles).edge_sigma_m2,
            0.5 * u2.edge_sigma_m2);
}

TEST(AreaUncertaintyTest, BoundaryNoMaskCoversIsCountedAsUnseen) {
  const IceMap map = DiscMap();
  IceObservation o = ViewFrom({-60, 0, 10}, 0.01);
  o.mask.setTo(0);  // undecided everywhere
  const AreaUncertainty u = EstimateAreaUncertainty(map, {o}, 0.0, 0.0, 0.0);
  EXPECT_GT(u.unseen_edge_cells, 100);
  EXPECT_DOUBLE_EQ(u.edge_sigma_m2, 0.0);
  EdgeUncertaintyOptions bad;
  bad.correlation_length_m = 0.0;
  EXPECT_THROW(EstimateAreaUncertainty(map, {o}, 0.0, 0.0, 0.0, bad), std::invalid_argument);
}

}  // namespace
}  // namespace icewatch::measure
