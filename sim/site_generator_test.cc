// The site generator checked by means of its own: scanline areas, segment intersection, the
// renderer's boxes and boards (sim/scene_objects.h) for lines of sight, ArUco detection on
// rendered frames. Seeds 1..50 for the geometry, 1..3 for the rendered markers.
#include "sim/site_generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <opencv2/aruco.hpp>
#include <set>

#include "sim/renderer.h"
#include "sim/scene_objects.h"

namespace icewatch::sim {
namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
constexpr double kDeg = std::numbers::pi / 180.0;

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Closed segments touch or cross (collinear overlaps included).
bool SegmentsMeet(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b) {
  const auto on = [](const Vec2& s, const Vec2& e, const Vec2& x) {
    return std::min(s.x(), e.x()) - 1e-12 <= x.x() && x.x() <= std::max(s.x(), e.x()) + 1e-12 &&
           std::min(s.y(), e.y()) - 1e-12 <= x.y() && x.y() <= std::max(s.y(), e.y()) + 1e-12;
  };
  const double d1 = Cross(q - p, a - p), d2 = Cross(q - p, b - p);
  const double d3 = Cross(b - a, p - a), d4 = Cross(b - a, q - a);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return true;
  }
  return (d1 == 0 && on(p, q, a)) || (d2 == 0 && on(p, q, b)) || (d3 == 0 && on(a, b, p)) ||
         (d4 == 0 && on(a, b, q));
}

bool IsSimple(const Ring& r) {
  const std::size_t n = r.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // neighbours share a vertex
      if (SegmentsMeet(r[i], r[(i + 1) % n], r[j], r[(j + 1) % n])) return false;
    }
  }
  return true;
}

bool RingsMeet(const Ring& r, const Ring& s) {
  for (std::size_t i = 0; i < r.size(); ++i) {
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (SegmentsMeet(r[i], r[(i + 1) % r.size()], s[j], s[(j + 1) % s.size()])) return true;
    }
  }
  return false;
}

double RingDistance(const Ring& ring, const Vec2& p) {
  double d = 1e300;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2 a = ring[i], ab = ring[(i + 1) % ring.size()] - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    d = std::min(d, (a + t * ab - p).norm());
  }
  return d;
}

// Sorted x of the crossings of the rings' edges with the line y (even-odd: inside between
// pairs).
std::vector<double> RowCrossings(const std::vector<const Ring*>& rings, double y) {
  std::vector<double> xs;
  for (const Ring* r : rings) {
    for (std::size_t i = 0; i < r->size(); ++i) {
      const Vec2& a = (*r)[i];
      const Vec2& b = (*r)[(i + 1) % r->size()];
      if ((a.y() > y) != (b.y() > y))
        xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
    }
  }
  std::sort(xs.begin(), xs.end());
  return xs;
}

// Area of (even-odd union of the polygons' rings) inside clip, row by row every dy m.
double ScanlineArea(const std::vector<Polygon>& polygons, const Ring& clip, double dy) {
  std::vector<const Ring*> rings;
  for (const auto& pg : polygons) {
    for (const auto& r : pg) rings.push_back(&r);
  }
  if (rings.empty()) return 0.0;
  double lo = 1e300, hi = -1e300;
  for (const Vec2& p : clip) {
    lo = std::min(lo, p.y());
    hi = std::max(hi, p.y());
  }
  double area = 0.0;
  for (double y = lo + 0.5 * dy; y < hi; y += dy) {
    const std::vector<double> a = RowCrossings(rings, y), b = RowCrossings({&clip}, y);
    std::size_t i = 0, j = 0;
    while (i + 1 < a.size() && j + 1 < b.size()) {
      const double l = std::max(a[i], b[j]), r = std::min(a[i + 1], b[j + 1]);
      if (r > l) area += (r - l) * dy;
      if (a[i + 1] < b[j + 1]) {
        i += 2;
      } else {
        j += 2;
      }
    }
  }
  return area;
}

double Area(const Ring& r) {
  double a = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) a += Cross(r[i], r[(i + 1) % r.size()]);
  return 0.5 * a;
}

// Winding number of the ring around p, non-zero inside.
bool In(const Ring& r, const Vec2& p) {
  int wn = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Vec2& a = r[i];
    const Vec2& b = r[(i + 1) % r.size()];
    if (a.y() <= p.y()) {
      if (b.y() > p.y() && Cross(b - a, p - a) > 0) ++wn;
    } else if (b.y() <= p.y() && Cross(b - a, p - a) < 0) {
      --wn;
    }
  }
  return wn != 0;
}

// The commanded tilt a camera needs to look at p (its truth tilt offset removed).
double CommandedTilt(const ScenarioCamera& c, const Vec3& p) {
  const Vec3 v = p - c.enu;
  return std::atan2(-v.z(), v.head<2>().norm()) / kDeg - c.truth.tilt_offset_deg;
}

// Whether any box stands between eye and target (strictly before the target).
bool Blocked(const std::vector<BoxObject>& boxes, const Vec3& eye, const Vec3& target) {
  for (const auto& b : boxes) {
    double t;
    Vec3 n;
    if (IntersectBox(b, eye, target - eye, &t, &n) && t < 0.999) return true;
  }
  return false;
}

double Wrap180(double deg) { return std::remainder(deg, 360.0); }

Scenario Load(unsigned seed, const SiteGeneratorOptions& o = {}) {
  return ParseScenario(GenerateSite(seed, o).dump(), "generated-" + std::to_string(seed));
}

TEST(ClippedAreaTest, KnownShapes) {
  const Ring square{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  const Ring shifted{{5, 5}, {15, 5}, {15, 15}, {5, 15}};
  EXPECT_NEAR(ClippedArea({{square}}, shifted), 25.0, 1e-9);
  // A CW hole of 2 x 2 inside the overlap.
  const Ring hole{{6, 6}, {6, 8}, {8, 8}, {8, 6}};
  EXPECT_NEAR(ClippedArea({{square, hole}}, shifted), 21.0, 1e-9);
  // A non-convex clip: an L (area 75) around a polygon covering all of it.
  const Ring ell{{0, 0}, {10, 0}, {10, 5}, {5, 5}, {5, 10}, {0, 10}};
  const Ring big{{-1, -1}, {11, -1}, {11, 11}, {-1, 11}};
  EXPECT_NEAR(ClippedArea({{big}}, ell), 75.0, 1e-9);
  const Ring off_corner{{6, 6}, {16, 6}, {16, 16}, {6, 16}};  // in L's notch only
  EXPECT_NEAR(ClippedArea({{off_corner}}, ell), 0.0, 1e-9);
  const Ring over_corner{{4, 4}, {14, 4}, {14, 14}, {4, 14}};  // 6 x 6 minus the 5 x 5 notch
  EXPECT_NEAR(ClippedArea({{over_corner}}, ell), 11.0, 1e-9);
  EXPECT_NEAR(ClippedArea({{square}, {Ring{{20, 0}, {30, 0}, {30, 10}}}}, big), 100.0, 1e-9);
  EXPECT_NEAR(ClippedArea({}, big), 0.0, 0.0);
}

TEST(SiteGeneratorTest, SameSeedSameSiteOtherSeedOtherSite) {
  EXPECT_EQ(GenerateSite(7).dump(), GenerateSite(7).dump());
  EXPECT_NE(GenerateSite(7).dump(), GenerateSite(8).dump());
  SiteGeneratorOptions bad;
  bad.min_across_m = 700.0;
  EXPECT_THROW(GenerateSite(1, bad), std::invalid_argument);
}

TEST(SiteGeneratorTest, PerfectSurveyWritesNoTruthFields) {
  SiteGeneratorOptions o;
  o.survey_imperfections = false;
  const nlohmann::json j = GenerateSite(4, o);
  EXPECT_FALSE(j.contains("truth"));
  const Scenario s = Load(4, o);
  EXPECT_TRUE(s.waterline.empty());
  for (const auto& g : s.gcps) EXPECT_EQ(g.truth_enu, g.enu);
  for (const auto& c : s.cameras) EXPECT_EQ(c.truth.k1_offset, 0.0);
  for (const auto& e : s.ice) {
    EXPECT_EQ(e.water_level_offset_m, 0.0);
    EXPECT_FALSE(e.gauge_up_m.has_value());
  }
}

// Everything a site must satisfy, for seeds 1..50.
TEST(SiteGeneratorTest, FiftySeedsLoadAndHoldTheirPromises) {
  std::set<std::string> layouts, kinds, surfaces;
  int convex = 0;
  for (unsigned seed = 1; seed <= 50; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const nlohmann::json j = GenerateSite(seed);
    const Scenario s = ParseScenario(j.dump(), "generated");
    layouts.insert(j["generator"]["layout"].get<std::string>());
    convex += j["generator"]["convex"].get<bool>() ? 1 : 0;

    // Shoreline and waterline.
    ASSERT_TRUE(IsSimple(s.reservoir));
    EXPECT_GT(Area(s.reservoir), 0.0);
    double across = 0.0;
    for (const auto& p : s.reservoir) {
      for (const auto& q : s.reservoir) across = std::max(across, (p - q).norm());
    }
    EXPECT_GE(across, 149.9);
    EXPECT_LE(across, 600.1);
    ASSERT_EQ(s.waterline.size(), s.reservoir.size());
    ASSERT_TRUE(IsSimple(s.waterline));
    EXPECT_GT(Area(s.waterline), 0.0);
    std::vector<double> off;
    for (const auto& p : s.waterline) off.push_back(RingDistance(s.reservoir, p));
    std::sort(off.begin(), off.end());
    EXPECT_LE(off.back(), 0.5 + 1e-3);
    EXPECT_GE(off[off.size() / 10], 0.15);  // 90 % of the vertices at least 0.15 m off
    EXPECT_GE(off[off.size() / 2], 0.2);
    const Ring& water = s.TrueWaterline();

    // Cameras.
    ASSERT_EQ(s.cameras.size(), 2u);
    const double baseline = (s.cameras[0].enu - s.cameras[1].enu).head<2>().norm();
    EXPECT_GE(baseline, 60.0);
    EXPECT_LE(baseline, 250.0);
    for (const auto& c : s.cameras) {
      const Vec2 at = c.enu.head<2>();
      EXPECT_FALSE(In(s.reservoir, at));
      EXPECT_FALSE(In(water, at));
      EXPECT_LE(RingDistance(s.reservoir, at), 15.0);
      const double h = c.enu.z() - s.surface_up_m;
      EXPECT_GE(h, 6.0);
      EXPECT_LE(h, 20.0);
      EXPECT_GE(c.truth.pan_zero_azimuth_deg, 0.0);
      EXPECT_LT(c.truth.pan_zero_azimuth_deg, 360.0);
      EXPECT_LE(std::abs(c.truth.tilt_offset_deg), 1.5);
      EXPECT_LE(std::abs(c.truth.roll_deg), 0.4);
      EXPECT_LE(std::abs(c.truth.focal_scale - 1.0), 0.03);
      EXPECT_LE(std::abs(c.truth.k1_offset), 0.02);
      EXPECT_GE(c.ptz.repeatability_deg, 0.02);
      EXPECT_LE(c.ptz.repeatability_deg, 0.1);
    }

    // The cameras see the reservoir: every shoreline vertex within the tilt range and (95 %)
    // not behind a landmark or GCP post.
    const std::vector<GcpBoard> boards = MakeGcpBoards(s);
    const std::vector<BoxObject> boxes = MakeBoxes(s, boards);
    for (const auto& c : s.cameras) {
      int clear = 0;
      for (const auto& p : s.reservoir) {
        const Vec3 q(p.x(), p.y(), s.surface_up_m);
        const double tilt = CommandedTilt(c, q);
        EXPECT_GE(tilt, c.ptz.tilt_min_deg);
        EXPECT_LE(tilt, c.ptz.tilt_max_deg);
        clear += Blocked(boxes, c.enu, q) ? 0 : 1;
      }
      EXPECT_GE(clear, 0.95 * s.reservoir.size()) << c.id;
    }

    // GCPs: on land by the water, seen from the front by both cameras, unobstructed, spread.
    ASSERT_GE(s.gcps.size(), 4u);
    ASSERT_LE(s.gcps.size(), 8u);
    for (std::size_t i = 0; i < s.gcps.size(); ++i) {
      const auto& g = s.gcps[i];
      const Vec2 at = g.truth_enu.head<2>();
      EXPECT_FALSE(In(s.reservoir, at));
      EXPECT_FALSE(In(water, at));
      EXPECT_LE(RingDistance(s.reservoir, at), 5.0);
      EXPECT_GT((g.truth_enu - g.enu).norm(), 0.0);  // RTK error
      EXPECT_LE((g.truth_enu - g.enu).head<2>().norm(), 0.1);
      for (const auto& c : s.cameras) {
        const Vec3 to = (c.enu - boards[i].centre).normalized();
        EXPECT_GT(to.dot(boards[i].normal), std::cos(65 * kDeg)) << g.id << " " << c.id;
        const double tilt = CommandedTilt(c, g.truth_enu);
        EXPECT_GE(tilt, c.ptz.tilt_min_deg);
        EXPECT_LE(tilt, c.ptz.tilt_max_deg);
        for (int k = 0; k < 4; ++k) {
          EXPECT_FALSE(Blocked(boxes, c.enu, boards[i].MarkerCorner(k))) << g.id << " " << c.id;
        }
      }
    }
    for (const auto& c : s.cameras) {
      std::vector<double> az;
      for (const auto& g : s.gcps) {
        az.push_back(std::atan2(g.truth_enu.x() - c.enu.x(), g.truth_enu.y() - c.enu.y()) / kDeg);
      }
      double span = 0.0;
      for (double a : az) {
        for (double b : az) span = std::max(span, std::abs(Wrap180(a - b)));
      }
      EXPECT_GE(span, 30.0) << c.id;
    }

    // Landmarks on land.
    EXPECT_GE(s.landmarks.size(), 3u);
    for (const auto& l : s.landmarks) {
      EXPECT_TRUE(l.kind == "tree" || l.kind == "building" || l.kind == "post") << l.kind;
      EXPECT_FALSE(In(water, l.enu.head<2>()));
    }

    // Epochs: sorted, valid polygons, areas by a scanline count, levels and gauge.
    ASSERT_GE(s.ice.size(), 5u);
    for (std::size_t e = 0; e < s.ice.size(); ++e) {
      const IceEpoch& ep = s.ice[e];
      SCOPED_TRACE("epoch " + ep.from_iso);
      if (e > 0) {
        EXPECT_LT(s.ice[e - 1].from, ep.from);
      }
      const std::string kind = j["ice"][e]["kind"].get<std::string>();
      kinds.insert(kind);
      if (!ep.polygons.empty()) surfaces.insert(j["ice"][e]["surface"].get<std::string>());
      for (std::size_t p = 0; p < ep.polygons.size(); ++p) {
        const Polygon& pg = ep.polygons[p];
        ASSERT_FALSE(pg.empty());
        for (std::size_t r = 0; r < pg.size(); ++r) {
          EXPECT_TRUE(IsSimple(pg[r])) << "polygon " << p << " ring " << r;
          if (r == 0) {
            EXPECT_GT(Area(pg[r]), 0.0);
          } else {
            EXPECT_LT(Area(pg[r]), 0.0);
            EXPECT_FALSE(RingsMeet(pg[0], pg[r]));
            EXPECT_TRUE(In(pg[0], pg[r][0]));
            for (std::size_t o = 1; o < r; ++o) EXPECT_FALSE(RingsMeet(pg[o], pg[r]));
          }
        }
        for (std::size_t q = 0; q < p; ++q) {
          EXPECT_FALSE(RingsMeet(pg[0], ep.polygons[q][0]));
          EXPECT_FALSE(In(pg[0], ep.polygons[q][0][0]));
          EXPECT_FALSE(In(ep.polygons[q][0], pg[0][0]));
        }
      }
      const double scan = ScanlineArea(ep.polygons, water, 0.1);
      EXPECT_NEAR(ep.truth_area_m2, scan, std::max(1.0, 2e-4 * scan)) << kind;
      if (kind == "open water") {
        EXPECT_EQ(ep.truth_area_m2, 0.0);
      }
      if (kind == "full cover") {  // the whole water but its air hole, if any
        double holes = 0.0;
        for (std::size_t r = 1; r < ep.polygons.front().size(); ++r)
          holes += Area(ep.polygons.front()[r]);
        EXPECT_NEAR(ep.truth_area_m2, Area(water) + holes, 0.02);
      }
      if (kind == "shore ice" || kind == "sheet with leads" || kind == "floes") {
        EXPECT_GT(ep.truth_area_m2, 0.01 * Area(water)) << kind;
        EXPECT_LT(ep.truth_area_m2, 0.99 * Area(water)) << kind;
      }
      EXPECT_LE(std::abs(ep.water_level_offset_m), 0.5);
      ASSERT_TRUE(ep.gauge_up_m.has_value());
      EXPECT_NEAR(*ep.gauge_up_m, s.TrueSurfaceUp(&ep), 0.03);
    }
  }
  EXPECT_EQ(layouts, (std::set<std::string>{"one shore", "opposite shores"}));
  EXPECT_GT(convex, 0);
  EXPECT_LT(convex, 50);
  EXPECT_EQ(kinds, (std::set<std::string>{"open water", "shore ice", "sheet with leads", "floes",
                                          "full cover"}));
  EXPECT_EQ(surfaces, (std::set<std::string>{"clear", "grey", "snow"}));
}

// Zoom at which a marker of side m at distance d spans about px pixels.
double ZoomFor(const ScenarioCamera& c, double d, double m, double px) {
  const double f_mm = px * d / m * c.sensor.pixel_um * 1e-3;
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 50; ++i) {
    const double z = 0.5 * (lo + hi);
    (Interpolate(c.lens.zoom_curve_mm, z) < f_mm ? lo : hi) = z;
  }
  return 0.5 * (lo + hi);
}

// Seeds 1..3: every GCP's ArUco marker is found, with its id, in a frame of each camera aimed
// at it (true pointing, no noise).
TEST(SiteGeneratorTest, RenderedMarkersAreDetectedFromBothCameras) {
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Scenario s = Load(seed);
    RenderOptions o;
    o.noise = false;
    o.jpeg = false;
    o.truth_mask = false;
    const Renderer renderer(s, o);
    const std::vector<GcpBoard> boards = MakeGcpBoards(s);
    for (const auto& c : s.cameras) {
      for (std::size_t i = 0; i < boards.size(); ++i) {
        const Vec3 v = boards[i].centre - c.enu;
        TruePointing p;
        p.azimuth_deg = std::atan2(v.x(), v.y()) / kDeg;
        p.depression_deg = std::atan2(-v.z(), v.head<2>().norm()) / kDeg;
        p.roll_deg = c.truth.roll_deg;
        p.zoom = ZoomFor(c, v.norm(), boards[i].marker_m, 60.0);
        const RenderedFrame f = renderer.Render(c, p, s.ice.front().from + std::chrono::hours(1));
        std::vector<int> ids;
        std::vector<std::vector<cv::Point2f>> corners;
        cv::aruco::detectMarkers(f.image, dict, corners, ids, params);
        EXPECT_NE(std::find(ids.begin(), ids.end(), static_cast<int>(i)), ids.end())
            << "seed " << seed << " " << c.id << " " << s.gcps[i].id;
      }
    }
  }
}

}  // namespace
}  // namespace icewatch::sim
