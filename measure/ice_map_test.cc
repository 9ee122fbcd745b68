#include "measure/ice_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <vector>

namespace icewatch::measure {
namespace {

// Rectangular reservoir 200 m x 250 m; a straight-down camera 600 m above its centre sees all of
// it at ~0.3 m/px, an exact oracle for the fusion and the area bookkeeping.
const Ring2 kReservoir = {{-100, 0}, {100, 0}, {100, 250}, {-100, 250}};

CameraView TopDownView() {
  CameraView v;
  v.center_in_enu = {0, 125, 600};
  v.angles = {0.0, DegToRad(90.0), 0.0};
  v.intrinsics.width = 900;
  v.intrinsics.height = 1000;
  v.intrinsics.fx = v.intrinsics.fy = 2000.0;
  v.intrinsics.cx = 449.5;
  v.intrinsics.cy = 499.5;
  return v;
}

// A pinhole camera at `center` aimed level-rolled at the water point `target` (surface at 0).
CameraView AimedView(const Eigen::Vector3d& center, const Eigen::Vector2d& target, double f,
                     int width, int height) {
  CameraView v;
  v.center_in_enu = center;
  const Eigen::Vector2d d = target - center.head<2>();
  v.angles = {std::atan2(d.x(), d.y()), std::atan2(center.z(), d.norm()), 0.0};
  v.intrinsics.width = width;
  v.intrinsics.height = height;
  v.intrinsics.fx = v.intrinsics.fy = f;
  v.intrinsics.cx = 0.5 * (width - 1);
  v.intrinsics.cy = 0.5 * (height - 1);
  return v;
}

bool InReservoir(const Eigen::Vector2d& g) {
  return g.x() >= -100 && g.x() <= 100 && g.y() >= 0 && g.y() <= 250;
}

using IceTruth = std::function<bool(const Eigen::Vector2d&)>;

cv::Mat1b RenderMask(const CameraView& view, const IceTruth& is_ice) {
  cv::Mat1b mask(view.intrinsics.height, view.intrinsics.width, static_cast<unsigned char>(0));
  for (int r = 0; r < mask.rows; ++r) {
    for (int c = 0; c < mask.cols; ++c) {
      const GroundHit hit = GroundPointFromPixel(view, {c, r}, 0.0);
      if (!hit.ok()) continue;
      const Eigen::Vector2d g = hit.point_in_enu.head<2>();
      if (!InReservoir(g)) continue;
      mask(r, c) = is_ice(g) ? 2 : 1;
    }
  }
  return mask;
}

// A floe (disc R = 50 m) with an open lead (disc r = 10 m) and shore ice along the south bank.
bool DiscAndBand(const Eigen::Vector2d& g) {
  const bool floe =
      (g - Eigen::Vector2d(0, 125)).norm() < 50 && (g - Eigen::Vector2d(10, 130)).norm() >= 10;
  return floe || g.y() < 20;
}
const double kDiscAndBandArea = M_PI * (50 * 50 - 10 * 10) + 200 * 20;

IceObservation Observe(const CameraView& view, const IceTruth& truth) {
  IceObservation o;
  o.view = view;
  o.mask = RenderMask(view, truth);
  return o;
}

// The map's code of the cell holding ground point g.
unsigned char CellAt(const IceMap& m, const Eigen::Vector2d& g) {
  const int col = static_cast<int>(std::floor((g.x() - m.raster_origin_en.x()) / m.cell_m));
  const int row = static_cast<int>(std::floor((m.raster_origin_en.y() - g.y()) / m.cell_m));
  return m.raster(row, col);
}

TEST(IceMap, FloeWithLeadAndShoreIce) {
  const IceMap map = BuildIceMap(kReservoir, 0.0, {Observe(TopDownView(), DiscAndBand)}, {});
  EXPECT_NEAR(map.reservoir_area_m2, 50000.0, 1e-9);
  EXPECT_NEAR(map.coverage, 1.0, 0.0005);
  EXPECT_NEAR(map.ice_area_m2, kDiscAndBandArea, 0.002 * kDiscAndBandArea);
  EXPECT_NEAR(map.ice_fraction, kDiscAndBandArea / 50000.0, 0.002);
  ASSERT_EQ(map.ice_polygons.size(), 2u);
  double polygons_area = 0;
  int holes = 0;
  for (const auto& p : map.ice_polygons) {
    EXPECT_GT(SignedRingArea(p[0]), 0.0);  // exterior CCW
    for (size_t h = 1; h < p.size(); ++h) {
      EXPECT_LT(SignedRingArea(p[h]), 0.0);  // holes CW
      ++holes;
    }
    polygons_area += PolygonAreaEnu(p);
  }
  EXPECT_EQ(holes, 1);
  // Contours through boundary cell centres lose about half a cell along the perimeter.
  EXPECT_NEAR(polygons_area, kDiscAndBandArea, 0.02 * kDiscAndBandArea);
}

TEST(IceMap, OpenWaterIsZeroIce) {
  const IceMap map = BuildIceMap(
      kReservoir, 0.0, {Observe(TopDownView(), [](const Eigen::Vector2d&) { return false; })}, {});
  EXPECT_EQ(map.ice_area_m2, 0.0);
  EXPECT_EQ(map.ice_fraction, 0.0);
  EXPECT_TRUE(map.ice_polygons.empty());
  EXPECT_NEAR(map.coverage, 1.0, 0.002);
  const nlohmann::json g = IceMapGeoJson(map, EnuFrame({46.5, 9.8, 1800}), 0.0);
  EXPECT_EQ(g["features"][0]["properties"]["ice_area_m2"], 0.0);
  EXPECT_TRUE(g["features"][0]["geometry"]["coordinates"].empty());
}

TEST(IceMap, FullCoverMinusLead) {
  const auto full = [](const Eigen::Vector2d& g) {
    return (g - Eigen::Vector2d(-30, 60)).norm() >= 15;
  };
  const IceMap map = BuildIceMap(kReservoir, 0.0, {Observe(TopDownView(), full)}, {});
  const double truth = 50000.0 - M_PI * 15 * 15;
  EXPECT_NEAR(map.ice_area_m2, truth, 0.0005 * truth);
  ASSERT_EQ(map.ice_polygons.size(), 1u);
  EXPECT_EQ(map.ice_polygons[0].size(), 2u);  // the reservoir-wide floe and its lead
  const nlohmann::json g = IceMapGeoJson(map, EnuFrame({46.5, 9.8, 1800}), 0.0);
  EXPECT_EQ(g["features"][0]["geometry"]["coordinates"][0].size(), 2u);
}

TEST(IceMap, CoverageCountsOnlyObservedCells) {
  IceObservation o = Observe(TopDownView(), DiscAndBand);
  // The camera's segmentation is undecided on the image's western half (x < 0 m).
  o.mask.colRange(0, 450).setTo(0);
  const IceMap map = BuildIceMap(kReservoir, 0.0, {o}, {});
  EXPECT_NEAR(map.coverage, 0.5, 0.01);
  int unobserved = 0;
  for (int r = 0; r < map.raster.rows; ++r) {
    for (int c = 0; c < map.raster.cols; ++c) unobserved += map.raster(r, c) == kCellUnobserved;
  }
  EXPECT_NEAR(unobserved * 0.0625, 25000.0, 300.0);
  // The eastern half of the truth: half the shore band, the floe minus the lead (lead is east).
  EXPECT_GT(map.ice_area_m2, 0.3 * kDiscAndBandArea);
  EXPECT_LT(map.ice_area_m2, 0.6 * kDiscAndBandArea);
}

// Oblique shore cameras 10 m up: the soft fusion still measures a floe; a depression error of one
// camera biases its footprint, and the stereo anchors' correction removes most of the bias.
TEST(IceMap, ObliqueStationWithDepressionCorrection) {
  const auto floe = [](const Eigen::Vector2d& g) {
    return (g - Eigen::Vector2d(0, 150)).norm() < 30;
  };
  auto view = [](double e) { return AimedView({e, -20, 10}, {0, 150}, 3500.0, 1280, 720); };
  const CameraView a = view(-60), b = view(60);
  const double truth = M_PI * 30 * 30;
  IceObservation oa = Observe(a, floe), ob = Observe(b, floe);
  const IceMap exact = BuildIceMap(kReservoir, 0.0, {oa, ob}, {});
  // Only the near water and the floe are in view: measure the floe, not the reservoir.
  EXPECT_NEAR(exact.ice_area_m2, truth, 0.02 * truth);

  // Camera A believes it looks 0.1 deg lower than it does: its footprint shrinks towards it.
  oa.view.angles.depression_rad += DegToRad(0.1);
  ob.mask.setTo(0);  // only A sees the floe, so its bias shows
  const IceMap biased = BuildIceMap(kReservoir, 0.0, {oa}, {});
  EXPECT_GT(std::abs(biased.ice_area_m2 - truth), 0.05 * truth);
  // The stereo anchors of A's edge against B give the correction.
  EdgePolyline edge;
  for (int i = 0; i <= 90; ++i) {
    const double t = M_PI * (1.1 + 0.8 * i / 90.0);
    const Eigen::Vector2d g =
        Eigen::Vector2d(0, 150) + 30 * Eigen::Vector2d(std::cos(t), std::sin(t));
    const Projection p = PixelFromEnuPoint(a, {g.x(), g.y(), 0.0});
    if (p.ok()) edge.points.emplace_back(p.pixel.x(), p.pixel.y());
  }
  ViewErrorModel err;
  err.depression_deg = 0.1;
  const TriangulatedEdge tri =
      TriangulateEdge({edge}, oa.view, err, b, {}, RenderMask(b, floe), 0.0);
  ASSERT_GT(tri.correction_samples, 40);
  oa.depression_correction_rad = tri.depression_correction_a_rad;
  const IceMap corrected = BuildIceMap(kReservoir, 0.0, {oa}, {tri});
  EXPECT_NEAR(corrected.ice_area_m2, truth, 0.02 * truth);
  EXPECT_GT(corrected.area_sigma_m2, 0.0);
}

// A 3 m strip of open water across the line of sight at 200 m from a 10 m high camera: three
// wide views (4 m per row there) see ice across it, a zoomed one (0.5 m per row) sees the strip.
// With the pose terms alone the three outvote it; the resolution term lets the zoomed view's
// label stand.
TEST(IceMap, AZoomedViewOutvotesWideViewsThatCannotResolveAStrip) {
  const auto strip = [](const Eigen::Vector2d& g) { return g.y() < 149.0 || g.y() > 152.0; };
  const auto all_ice = [](const Eigen::Vector2d&) { return true; };
  auto view = [](double e, double f) { return AimedView({e, -50, 10}, {0, 150.5}, f, 640, 480); };
  const std::vector<IceObservation> obs = {
      Observe(view(-5, 1000), all_ice), Observe(view(0, 1000), all_ice),
      Observe(view(5, 1000), all_ice), Observe(view(0, 8000), strip)};
  IceMapOptions pose_only;
  pose_only.vote_resolution_px = 0.0;
  const IceMap outvoted = BuildIceMap(kReservoir, 0.0, obs, {}, pose_only);
  const IceMap resolved = BuildIceMap(kReservoir, 0.0, obs, {});
  for (const double n : {149.6, 150.5, 151.4}) {
    SCOPED_TRACE(n);
    EXPECT_EQ(CellAt(outvoted, {0.0, n}), kCellIce);
    EXPECT_EQ(CellAt(resolved, {0.0, n}), kCellWater);
  }
  // Beside the strip every view agrees.
  EXPECT_EQ(CellAt(resolved, {0.0, 147.0}), kCellIce);
  EXPECT_EQ(CellAt(resolved, {0.0, 154.0}), kCellIce);
  pose_only.vote_resolution_px = -1.0;
  EXPECT_THROW(BuildIceMap(kReservoir, 0.0, obs, {}, pose_only), std::invalid_argument);
}

// In fog a zoomed frame can see too little of a lead to split, and its one class (ice, from the
// frame's median) covers the lead too. It outweighs a wider split view that shows the lead,
// unless a one-class vote counts for less (single_class_vote_weight).
TEST(IceMap, AOneClassMaskDoesNotOutvoteASplitOne) {
  const auto lead = [](const Eigen::Vector2d& g) {
    return (g - Eigen::Vector2d(0, 150)).norm() > 6.0;
  };
  const auto all_ice = [](const Eigen::Vector2d&) { return true; };
  auto view = [](double f) { return AimedView({0, -50, 10}, {0, 150}, f, 640, 480); };
  std::vector<IceObservation> obs = {Observe(view(4000), lead), Observe(view(16000), all_ice)};
  obs[1].single_class = true;
  IceMapOptions equal;
  equal.single_class_vote_weight = 1.0;
  const IceMap outvoted = BuildIceMap(kReservoir, 0.0, obs, {}, equal);
  const IceMap weighted = BuildIceMap(kReservoir, 0.0, obs, {});
  for (const Eigen::Vector2d& g : {Eigen::Vector2d(0, 150), Eigen::Vector2d(-4, 148)}) {
    SCOPED_TRACE(g.transpose());
    EXPECT_EQ(CellAt(outvoted, g), kCellIce);
    EXPECT_EQ(CellAt(weighted, g), kCellWater);
  }
  EXPECT_EQ(CellAt(weighted, {0.0, 160.0}), kCellIce);  // beside the lead both agree
  for (const double bad : {0.0, 1.5}) {
    equal.single_class_vote_weight = bad;
    EXPECT_THROW(BuildIceMap(kReservoir, 0.0, obs, {}, equal), std::invalid_argument) << bad;
  }
}

// A band of ice 0.9 m wide across the line of sight at 170 m from a 10 m high camera is one image
// row: a mask blurred over a pixel before sampling loses three quarters of it (9 of 36 m2 left),
// the default keeps it to a row's quantisation (32 m2).
TEST(IceMap, ThinFarBandKeepsItsArea) {
  const auto band = [](const Eigen::Vector2d& g) {
    return std::abs(g.x()) < 20 && g.y() >= 150 && g.y() < 150.9;
  };
  CameraView v;
  v.center_in_enu = {0, -20, 10};
  v.angles = {0.0, std::atan2(10.0, 170.0), 0.0};
  v.intrinsics.width = 1280;
  v.intrinsics.height = 720;
  v.intrinsics.fx = v.intrinsics.fy = 3500.0;
  v.intrinsics.cx = 639.5;
  v.intrinsics.cy = 359.5;
  const double truth = 40 * 0.9;
  const std::vector<IceObservation> obs = {Observe(v, band)};
  const IceMap sharp = BuildIceMap(kReservoir, 0.0, obs, {});
  EXPECT_NEAR(sharp.ice_area_m2, truth, 0.15 * truth);  // a row is 0.8 m there
  IceMapOptions blurred;
  blurred.mask_sigma_px = 1.0;
  EXPECT_LT(BuildIceMap(kReservoir, 0.0, obs, {}, blurred).ice_area_m2, 0.5 * truth);
}

// The ROI stops a little inside the shoreline (its erosion, the ray-cast step; here a 0.45 m
// band): the fill from the observed neighbours carries full cover out to the shoreline.
TEST(IceMap, FullCoverReachesAShorelineTheMaskStopsShortOf) {
  const auto inner = [](const Eigen::Vector2d& g) {
    return g.x() >= -99.55 && g.x() <= 99.55 && g.y() >= 0.45 && g.y() <= 249.55;
  };
  IceObservation o = Observe(TopDownView(), [](const Eigen::Vector2d&) { return true; });
  for (int r = 0; r < o.mask.rows; ++r) {
    for (int c = 0; c < o.mask.cols; ++c) {
      const GroundHit hit = GroundPointFromPixel(o.view, {c, r}, 0.0);
      if (hit.ok() && !inner(hit.point_in_enu.head<2>())) o.mask(r, c) = 0;
    }
  }
  // Measured: coverage 0.998 / ice 49,900 m2 with the default (2 cells), 0.996 / 49,800 m2
  // with one cell.
  const IceMap map = BuildIceMap(kReservoir, 0.0, {o}, {});
  EXPECT_GT(map.coverage, 0.9975);
  EXPECT_NEAR(map.ice_area_m2, 50000.0, 0.0025 * 50000.0);
  IceMapOptions one_ring;
  one_ring.shore_fill_cells = 1;
  EXPECT_LT(BuildIceMap(kReservoir, 0.0, {o}, {}, one_ring).coverage, 0.9965);
}

TEST(IceMap, EdgeAreaSigmaOfAStraightEdge) {
  // 11 points 1 m apart along east, each with 0.1 m sigma north: sqrt(sum (0.1 l_i)^2).
  TriangulatedEdge e;
  std::vector<TriangulatedEdgePoint> line(11);
  for (int i = 0; i <= 10; ++i) {
    line[i].point_en = {i, 0};
    line[i].covariance << 1.0, 0.0, 0.0, 0.01;  // large along the edge: does not count
  }
  e.polylines.push_back(line);
  const double expected = 0.1 * std::sqrt(9 * 1.0 + 2 * 0.25);
  EXPECT_NEAR(EdgeAreaSigma({e}), expected, 1e-12);
}

// Run-length packing is lossless: every pixel reads back, the decoded mask is the mask, and the
// map fused from packed masks is the map fused from full ones, cell for cell.
TEST(IceMap, APackedMaskIsTheMaskExactlyAndFusesTheSame) {
  cv::Mat1b speckled(37, 301);
  cv::RNG rng(7);
  for (int r = 0; r < speckled.rows; ++r) {
    for (int c = 0; c < speckled.cols; ++c) {
      // Long runs on some rows, a label change every pixel on others, the row ends included.
      speckled(r, c) = static_cast<unsigned char>(r % 3 == 0 ? rng.uniform(0, 3) : (c / 50) % 3);
    }
  }
  const RunLengthMask packed(speckled);
  ASSERT_EQ(packed.rows(), speckled.rows);
  ASSERT_EQ(packed.cols(), speckled.cols);
  for (int r = 0; r < speckled.rows; ++r) {
    for (int c = 0; c < speckled.cols; ++c) {
      ASSERT_EQ(packed.At(r, c), speckled(r, c)) << r << ", " << c;
    }
  }
  EXPECT_EQ(cv::countNonZero(packed.Decode() != speckled), 0);
  EXPECT_TRUE(RunLengthMask().empty());
  EXPECT_THROW(RunLengthMask(cv::Mat1b(1, 70000, static_cast<unsigned char>(1))),
               std::invalid_argument);

  const IceObservation full = Observe(TopDownView(), DiscAndBand);
  IceObservation compact = full;
  compact.packed_mask = std::make_shared<const RunLengthMask>(full.mask);
  compact.mask.release();
  EXPECT_LT(compact.packed_mask->bytes(), full.mask.total() / 20)
      << "a mask of a few regions packs to a few percent of its pixels";
  const IceMap a = BuildIceMap(kReservoir, 0.0, {full}, {});
  const IceMap b = BuildIceMap(kReservoir, 0.0, {compact}, {});
  EXPECT_EQ(a.ice_area_m2, b.ice_area_m2);
  EXPECT_EQ(a.coverage, b.coverage);
  ASSERT_EQ(a.raster.size(), b.raster.size());
  EXPECT_EQ(cv::countNonZero(a.raster != b.raster), 0);
  EXPECT_EQ(cv::countNonZero(a.ice_probability != b.ice_probability), 0);
  // A packed mask of the wrong size is refused as a full one is.
  IceObservation small;
  small.view = TopDownView();
  small.packed_mask =
      std::make_shared<const RunLengthMask>(cv::Mat1b(10, 10, static_cast<unsigned char>(1)));
  EXPECT_THROW(BuildIceMap(kReservoir, 0.0, {small}, {}), std::invalid_argument);
}

// Inside a sheet of water, one view's ice outvoted by two others (p = 1/3 there) is water: the
// ramp's sub-cell share applies across the map's edge only (area_ramp_cells), not to a plateau
// of disagreeing votes, which the whole-map ramp (-1) counted as a sixth of the patch.
TEST(IceMap, DisagreeingViewsInsideASheetCountByTheirClassNotTheRamp) {
  const auto water = [](const Eigen::Vector2d&) { return false; };
  const auto patch = [](const Eigen::Vector2d& g) {
    return (g - Eigen::Vector2d(0, 125)).norm() < 30.0;
  };
  const std::vector<IceObservation> obs = {
      Observe(TopDownView(), water), Observe(TopDownView(), water), Observe(TopDownView(), patch)};
  const IceMap map = BuildIceMap(kReservoir, 0.0, obs, {});
  EXPECT_LT(map.ice_area_m2, 1.0);
  EXPECT_EQ(cv::countNonZero(map.raster == kCellIce), 0);
  IceMapOptions everywhere;
  everywhere.area_ramp_cells = -1;
  const IceMap old = BuildIceMap(kReservoir, 0.0, obs, {}, everywhere);
  const double patch_area = M_PI * 30.0 * 30.0;
  EXPECT_NEAR(old.ice_area_m2, patch_area / 6.0, 0.03 * patch_area / 6.0);
  // Across a real edge the ramp still places it: one view of the floe, with and without.
  const IceMap edge = BuildIceMap(kReservoir, 0.0, {Observe(TopDownView(), DiscAndBand)}, {});
  const IceMap edge_all =
      BuildIceMap(kReservoir, 0.0, {Observe(TopDownView(), DiscAndBand)}, {}, everywhere);
  EXPECT_NEAR(edge.ice_area_m2, edge_all.ice_area_m2, 1e-6 * kDiscAndBandArea);
  IceMapOptions bad;
  bad.area_ramp_cells = -2;
  EXPECT_THROW(BuildIceMap(kReservoir, 0.0, {}, {}, bad), std::invalid_argument);
}

TEST(IceMap, BadInputs) {
  EXPECT_THROW(BuildIceMap({{0, 0}, {1, 1}}, 0.0, {}, {}), std::invalid_argument);
  IceObservation o;
  o.view = TopDownView();
  o.mask = cv::Mat1b(10, 10, static_cast<unsigned char>(1));
  EXPECT_THROW(BuildIceMap(kReservoir, 0.0, {o}, {}), std::invalid_argument);
  IceMapOptions opt;
  opt.cell_m = 0.0;
  EXPECT_THROW(BuildIceMap(kReservoir, 0.0, {}, {}, opt), std::invalid_argument);
  // Nothing observed: zero coverage, zero ice, no error.
  const IceMap empty = BuildIceMap(kReservoir, 0.0, {}, {});
  EXPECT_EQ(empty.coverage, 0.0);
  EXPECT_EQ(empty.ice_area_m2, 0.0);
}

}  // namespace
}  // namespace icewatch::measure
