#include "measure/georef.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace icewatch::measure {
namespace {

const Wgs84 kOrigin{46.5, 9.8, 1800.0};

TEST(Georef, EnuRoundTrip) {
  const EnuFrame frame(kOrigin);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> d(-500, 500);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(d(rng), d(rng), d(rng) / 50);
    const Eigen::Vector3d back = frame.EnuFromWgs84(frame.Wgs84FromEnu(p));
    EXPECT_NEAR((back - p).norm(), 0.0, 1e-6);
  }
  const Eigen::Vector3d o = frame.EnuFromWgs84(kOrigin);
  EXPECT_NEAR(o.norm(), 0.0, 1e-9);
}

TEST(Georef, EnuKnownOffsets) {
  const EnuFrame frame(kOrigin);
  // 0.001 deg of latitude at 46.5 N: meridian radius M = a(1-e^2)/(1-e^2 sin^2)^1.5 = 6369081 m,
  // plus the 1800 m height: (M + h) * 1e-3 deg = 111.193 m north, dropping ~1 mm.
  const Eigen::Vector3d p = frame.EnuFromWgs84({46.501, 9.8, 1800.0});
  EXPECT_NEAR(p.x(), 0.0, 1e-6);
  EXPECT_NEAR(p.y(), 111.193, 0.005);
  EXPECT_LT(p.z(), 0.0);
  EXPECT_GT(p.z(), -0.01);
  // 0.001 deg of longitude: (N + h) cos(lat) * 1e-3 deg, N = 6389401 m -> 76.785 m east.
  const Eigen::Vector3d q = frame.EnuFromWgs84({46.5, 9.801, 1800.0});
  EXPECT_NEAR(q.x(), 76.785, 0.005);
}

TEST(Georef, BaselineAgreesWithEnu) {
  const EnuFrame frame(kOrigin);
  const Wgs84 a = frame.Wgs84FromEnu({-60.0, 10.0, 12.0});
  const Wgs84 b = frame.Wgs84FromEnu({90.0, 40.0, 9.0});
  const Baseline bl = BaselineBetween(a, b);
  const double horizontal = std::hypot(150.0, 30.0);
  // The geodesic runs on the ellipsoid, ~1800 m below the fixes: shorter by h/R.
  EXPECT_NEAR(bl.geodesic_m, horizontal * (1.0 - 1810.0 / 6.37e6), 0.005);
  EXPECT_NEAR(bl.horizontal_m, horizontal, 0.01);
  EXPECT_NEAR(bl.azimuth_deg, std::atan2(150.0, 30.0) * 180 / M_PI, 0.01);
  EXPECT_NEAR(bl.enu.z(), -3.0, 0.01);
  const Baseline back = BaselineBetween(b, a);
  EXPECT_NEAR(back.azimuth_deg, std::fmod(bl.back_azimuth_deg + 180.0, 360.0), 1e-6);
  EXPECT_THROW(BaselineBetween({95, 0, 0}, a), std::invalid_argument);
}

TEST(Georef, ShoelaceWithHoles) {
  const Ring2 square = {{0, 0}, {100, 0}, {100, 100}, {0, 100}};
  EXPECT_DOUBLE_EQ(SignedRingArea(square), 10000.0);
  Ring2 cw(square.rbegin(), square.rend());
  EXPECT_DOUBLE_EQ(SignedRingArea(cw), -10000.0);
  const Ring2 hole = {{10, 10}, {10, 30}, {30, 30}, {30, 10}};  // CW
  EXPECT_DOUBLE_EQ(PolygonAreaEnu({square, hole}), 9600.0);
  EXPECT_DOUBLE_EQ(PolygonAreaEnu({cw, Ring2(hole.rbegin(), hole.rend())}), 9600.0);
  EXPECT_DOUBLE_EQ(PolygonsAreaEnu({{square, hole}, {{{200, 0}, {210, 0}, {210, 10}}}}), 9650.0);
  EXPECT_DOUBLE_EQ(SignedRingArea({{0, 0}, {1, 1}}), 0.0);
}

TEST(Georef, EllipsoidalAreaCrossCheck) {
  const EnuFrame frame(kOrigin);
  // A 220 m x 300 m reservoir-sized ellipse with a hole.
  Ring2 ring, hole;
  for (int i = 0; i < 72; ++i) {
    const double t = 2 * M_PI * i / 72;
    ring.emplace_back(110 * std::cos(t) + 20, 150 * std::sin(t) + 100);
    hole.emplace_back(20 * std::cos(-t) + 30, 20 * std::sin(-t) + 90);
  }
  const Polygon2 poly = {ring, hole};
  const double planar = PolygonAreaEnu(poly);
  const double ellipsoid = PolygonAreaEllipsoid(poly, frame, 0.0);
  // The tangent plane and the ellipsoid (at the origin's height, here ~0 m) agree closely; at
  // 1800 m above the ellipsoid the planar area is larger by ~(1 + 2h/R).
  EXPECT_NEAR(ellipsoid / planar, 1.0 - 2 * 1800.0 / 6.37e6, 2e-5);
  EXPECT_GT(planar, 0.0);
}

TEST(Georef, GeoJsonOrientationAndClosure) {
  const EnuFrame frame(kOrigin);
  const Ring2 cw_ext = {{0, 0}, {0, 100}, {100, 100}, {100, 0}};
  const Ring2 ccw_hole = {{10, 10}, {30, 10}, {30, 30}, {10, 30}};
  const nlohmann::json g = GeoJsonMultiPolygon({{cw_ext, ccw_hole}}, frame, 0.0);
  ASSERT_EQ(g["type"], "MultiPolygon");
  const auto& rings = g["coordinates"][0];
  ASSERT_EQ(rings.size(), 2u);
  for (const auto& r : rings) {
    ASSERT_EQ(r.size(), 5u);
    EXPECT_EQ(r.front(), r.back());
  }
  // Signed area in lon/lat: exterior CCW (> 0), hole CW (< 0).
  auto signed_area = [](const nlohmann::json& r) {
    double s = 0;
    for (size_t i = 0; i + 1 < r.size(); ++i) {
      s += r[i][0].get<double>() * r[i + 1][1].get<double>() -
           r[i + 1][0].get<double>() * r[i][1].get<double>();
    }
    return s;
  };
  EXPECT_GT(signed_area(rings[0]), 0.0);
  EXPECT_LT(signed_area(rings[1]), 0.0);
  // [lon, lat] order.
  EXPECT_NEAR(rings[0][0][0].get<double>(), 9.8, 2e-3);
  EXPECT_NEAR(rings[0][0][1].get<double>(), 46.5, 2e-3);
  const nlohmann::json fc = GeoJsonFeatureCollection({}, frame, 0.0, {{"area_m2", 0.0}});
  EXPECT_EQ(fc["features"][0]["geometry"]["coordinates"].size(), 0u);
  EXPECT_EQ(fc["features"][0]["properties"]["area_m2"], 0.0);
}

}  // namespace
}  // namespace icewatch::measure
