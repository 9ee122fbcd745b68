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

// One error source at a time: only the bearing, only the depression or only the mask offset.
IceObservation Only(IceObservation o, double bearing_deg, double depression_deg) {
  o.error.bearing_deg = bearing_deg;
  o.error.depression_deg = depression_deg;
  o.error.height_m = 0.0;
  return o;
}

EdgeUncertaintyOptions NoMaskOffset() {
  EdgeUncertaintyOptions o;
  o.segmentation_px = 0.0;
  return o;
}

// The disc's boundary integral of f(n, u, r) dl, n its outward normal, u the horizontal unit
// from the camera, r the range (numerically, independent of the raster).
template <typename F>
double DiscIntegral(const Eigen::Vector3d& cam, F f) {
  const int n = 20000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double phi = 2.0 * M_PI * (i + 0.5) / n;
    const Eigen::Vector2d normal(std::cos(phi), std::sin(phi));
    const Eigen::Vector2d p = Eigen::Vector2d(0, 100) + 10.0 * normal;
    const Eigen::Vector2d d = p - cam.head<2>();
    sum += f(normal, d.normalized(), d.norm()) * (2.0 * M_PI * 10.0 / n);
  }
  return sum;
}

TEST(AreaUncertaintyTest, EachViewErrorMovesTheWholeBoundaryItCarries) {
  const IceMap map = DiscMap();
  const Eigen::Vector3d cam(-60, 0, 10);
  const IceObservation base = ViewFrom(cam, 0.0);
  // A depression error moves every edge point along its line of sight by r^2 / H per radian:
  // the disc's far side moves more than its near side, so its area changes by the integral.
  const double depression = DegToRad(0.01);
  const double along = DiscIntegral(cam, [](const Eigen::Vector2d& n, const Eigen::Vector2d& u,
                                            double r) { return n.dot(u) * r * r / 10.0; });
  const AreaUncertainty d =
      EstimateAreaUncertainty(map, {Only(base, 0.0, 0.01)}, 0.0, 0.0, 0.0, NoMaskOffset());
  EXPECT_NEAR(d.edge_length_m, 2 * M_PI * 10.0, 0.03 * 2 * M_PI * 10.0);
  EXPECT_EQ(d.unseen_edge_cells, 0);
  EXPECT_EQ(d.edge_views, 1);
  EXPECT_NEAR(d.edge_sigma_m2, depression * std::abs(along), 0.05 * depression * std::abs(along));
  // An azimuth error turns the disc about the camera: its area hardly changes, though each
  // point moves r x 0.05 deg (0.1 m) across the line of sight.
  const AreaUncertainty b =
      EstimateAreaUncertainty(map, {Only(base, 0.05, 0.0)}, 0.0, 0.0, 0.0, NoMaskOffset());
  EXPECT_LT(b.edge_sigma_m2, 0.05 * 0.1 * b.edge_length_m);
  EXPECT_GT(b.median_normal_sigma_m, 0.02) << "each point still moves";
  // The mask's offset grows the ice by its pixel footprint along the normal all round.
  EdgeUncertaintyOptions seg;
  seg.segmentation_px = 0.5;
  const double footprint =
      DiscIntegral(cam, [](const Eigen::Vector2d& n, const Eigen::Vector2d& u, double r) {
        const Eigen::Vector2d across(-u.y(), u.x());
        return std::hypot(n.dot(across) * r / 4000.0, n.dot(u) * r * r / (10.0 * 4000.0));
      });
  const AreaUncertainty s = EstimateAreaUncertainty(map, {Only(base, 0.0, 0.0)}, 0.0, 0.0, 0.0, seg);
  EXPECT_NEAR(s.edge_sigma_m2, 0.5 * footprint, 0.05 * 0.5 * footprint);
  // Two views of equal weight each carry half of the boundary, their errors independent:
  // 1/sqrt(2) of one view's sigma.
  const AreaUncertainty two = EstimateAreaUncertainty(
      map, {Only(base, 0.0, 0.01), Only(base, 0.0, 0.01)}, 0.0, 0.0, 0.0, NoMaskOffset());
  EXPECT_EQ(two.edge_views, 2);
  EXPECT_NEAR(two.edge_sigma_m2, d.edge_sigma_m2 / std::sqrt(2.0), 1e-6 * d.edge_sigma_m2);
  // A one-class view weighs less in the fusion, so it carries less of the boundary.
  IceObservation one_class = Only(base, 0.0, 0.01);
  one_class.single_class = true;
  const AreaUncertainty mixed = EstimateAreaUncertainty(
      map, {Only(base, 0.0, 0.01), one_class}, 0.0, 0.0, 0.0, NoMaskOffset());
  EXPECT_LT(mixed.edge_sigma_m2, d.edge_sigma_m2);
  EXPECT_GT(mixed.edge_sigma_m2, two.edge_sigma_m2);
  // The parts add in quadrature.
  const AreaUncertainty all = EstimateAreaUncertainty(map, {base}, 0.0, 3.0, 4.0);
  EXPECT_NEAR(all.total_sigma_m2,
              std::sqrt(all.edge_sigma_m2 * all.edge_sigma_m2 + 9.0 + 16.0 +
                        all.contested_sigma_m2 * all.contested_sigma_m2),
              1e-9);
}

TEST(AreaUncertaintyTest, BoundaryNoMaskCoversIsCountedAsUnseen) {
  const IceMap map = DiscMap();
  IceObservation o = ViewFrom({-60, 0, 10}, 0.01);
  o.mask.setTo(0);  // undecided everywhere
  const AreaUncertainty u = EstimateAreaUncertainty(map, {o}, 0.0, 0.0, 0.0);
  EXPECT_GT(u.unseen_edge_cells, 100);
  EXPECT_DOUBLE_EQ(u.edge_sigma_m2, 0.0);
  EXPECT_EQ(u.edge_views, 0);
  EdgeUncertaintyOptions bad;
  bad.segmentation_px = -1.0;
  try {
    EstimateAreaUncertainty(map, {o}, 0.0, 0.0, 0.0, bad);
    ADD_FAILURE() << "a negative segmentation_px was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("segmentation_px"), std::string::npos) << e.what();
  }
  EdgeUncertaintyOptions grid;
  grid.evidence_grid_m = 0.0;
  EXPECT_THROW(EstimateAreaUncertainty(map, {o}, 0.0, 0.0, 0.0, grid), std::invalid_argument);
}

// All water in the map; views from one place, each mask one class everywhere.
IceMap WaterMap() {
  IceMap map = DiscMap();
  map.raster.setTo(kCellWater);
  return map;
}

TEST(AreaUncertaintyTest, ViewsContradictingTheMapAwayFromItsEdgeAreWeakEvidence) {
  const Eigen::Vector3d cam(-60, 0, 10);
  const IceObservation water = ViewFrom(cam, 0.01);  // mask all 1 (water)
  IceObservation ice = ViewFrom(cam, 0.01);
  ice.mask.setTo(2);
  // Agreeing views: nothing contested.
  const AreaUncertainty agree = EstimateAreaUncertainty(WaterMap(), {water, water}, 0.0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(agree.contested_area_m2, 0.0);
  EXPECT_DOUBLE_EQ(agree.contested_sigma_m2, 0.0);
  // A one-class ice frame against a split water frame: it cannot show a minority class, so it
  // says nothing against the split frame: nothing contested.
  ice.single_class = true;
  const AreaUncertainty one = EstimateAreaUncertainty(WaterMap(), {water, ice}, 0.0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(one.contested_area_m2, 0.0);
  // Two one-class frames that disagree, and no split frame: each counts, q = 1/2 (the map's
  // class is the water one's), all the area both see in one region.
  IceObservation water_one = water;
  water_one.single_class = true;
  const AreaUncertainty two_one =
      EstimateAreaUncertainty(WaterMap(), {water_one, ice}, 0.0, 0.0, 0.0);
  EXPECT_GT(two_one.contested_area_m2, 0.5 * 40.0 * 40.0);
  EXPECT_LE(two_one.contested_area_m2, 40.0 * 40.0 + 1e-6);
  EXPECT_EQ(two_one.contested_regions, 1);
  EXPECT_NEAR(two_one.contested_sigma_m2, std::sqrt(0.5) * two_one.contested_area_m2,
              1e-3 * two_one.contested_area_m2);
  // Two split frames against one: q = 1/3.
  ice.single_class = false;
  const AreaUncertainty third =
      EstimateAreaUncertainty(WaterMap(), {water, water, ice}, 0.0, 0.0, 0.0);
  EXPECT_NEAR(third.contested_sigma_m2, std::sqrt(1.0 / 3.0) * third.contested_area_m2,
              1e-3 * third.contested_area_m2);
  // Two frames of equal weight that disagree: a coin toss, sqrt(1/2) of the area.
  const AreaUncertainty even = EstimateAreaUncertainty(WaterMap(), {water, ice}, 0.0, 0.0, 0.0);
  EXPECT_NEAR(even.contested_sigma_m2, std::sqrt(0.5) * even.contested_area_m2,
              1e-3 * even.contested_area_m2);
  EXPECT_NEAR(even.total_sigma_m2, even.contested_sigma_m2, 1e-6 * even.total_sigma_m2)
      << "no boundary: no edge term";
}

// The packed masks a daemon patrol holds give the same figures as the full ones.
TEST(AreaUncertaintyTest, PackedMasksGiveTheSameSigma) {
  const Eigen::Vector3d cam(-60, 0, 10);
  IceObservation water = ViewFrom(cam, 0.01);
  IceObservation ice = ViewFrom(cam, 0.01);
  ice.mask.setTo(2);
  ice.mask(cv::Rect(600, 400, 500, 200)).setTo(1);  // some water in the ice frame
  auto pack = [](IceObservation o) {
    o.packed_mask = std::make_shared<const RunLengthMask>(o.mask);
    o.mask.release();
    return o;
  };
  const AreaUncertainty full = EstimateAreaUncertainty(DiscMap(), {water, ice}, 0.0, 1.0, 2.0);
  const AreaUncertainty packed =
      EstimateAreaUncertainty(DiscMap(), {pack(water), pack(ice)}, 0.0, 1.0, 2.0);
  EXPECT_GT(full.contested_sigma_m2, 0.0);
  EXPECT_GT(full.edge_sigma_m2, 0.0);
  EXPECT_EQ(packed.edge_sigma_m2, full.edge_sigma_m2);
  EXPECT_EQ(packed.contested_area_m2, full.contested_area_m2);
  EXPECT_EQ(packed.contested_sigma_m2, full.contested_sigma_m2);
  EXPECT_EQ(packed.total_sigma_m2, full.total_sigma_m2);
  EXPECT_EQ(packed.edge_views, full.edge_views);
}

TEST(AreaUncertaintyTest, AContradictionThePoseExplainsIsLeftToTheEdgeTerm) {
  // The map's disc of ice, a frame that calls everything ice: the water near the disc (within
  // three of the frame's pointing sigmas of the map's edge) is not contested, the far water is.
  const IceMap map = DiscMap();
  IceObservation ice = ViewFrom({-60, 0, 10}, 0.01);
  ice.mask.setTo(2);
  const AreaUncertainty u = EstimateAreaUncertainty(map, {ice}, 0.0, 0.0, 0.0);
  const double water_seen = 40.0 * 40.0 - M_PI * 100.0;
  EXPECT_GT(u.contested_area_m2, 0.3 * water_seen);
  EXPECT_LT(u.contested_area_m2, water_seen - 2.0 * M_PI * 10.0 * 0.5)
      << "a band round the edge is left out";
  // Larger pointing sigmas explain more: the band widens.
  IceObservation blunt = ice;
  blunt.error.depression_deg = 0.2;
  const AreaUncertainty wide = EstimateAreaUncertainty(map, {blunt}, 0.0, 0.0, 0.0);
  EXPECT_LT(wide.contested_area_m2, u.contested_area_m2);
}

}  // namespace
}  // namespace icewatch::measure
