// The survey-truth fields (docs/site-generator.md): parsed when present, defaults when absent,
// and the renderer draws the truth (waterline, water level, GCP boards, lens k1) rather than
// the survey. Built on reservoir-a with fields added here.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/aruco.hpp>

#include "sim/camera_rays.h"
#include "sim/renderer.h"
#include "sim/scenario.h"
#include "sim/scene_objects.h"

namespace icewatch::sim {
namespace {

using nlohmann::json;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kPath = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

json Doc() {
  std::ifstream in(kPath);
  return json::parse(in);
}

Scenario Parse(const json& doc) { return ParseScenario(doc.dump(), "test.json"); }

std::string ErrorOf(const json& doc) {
  try {
    Parse(doc);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

// The outward unit normal of the shoreline's edge i -> i+1 (CCW ring).
Vec2 EdgeNormal(const Ring& r, std::size_t i) {
  const Vec2 t = r[(i + 1) % r.size()] - r[i];
  return Vec2(t.y(), -t.x()).normalized();
}

// The ring with every edge moved outward by d m (vertices at the meeting of the moved edges).
Ring Offset(const Ring& r, double d) {
  Ring out;
  const std::size_t n = r.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t h = (i + n - 1) % n;
    const Vec2 a = EdgeNormal(r, h), b = EdgeNormal(r, i);
    const Vec2 m = (a + b).normalized();
    out.push_back(r[i] + d / m.dot(b) * m);
  }
  return out;
}

json RingJson(const Ring& r) {
  json out = json::array();
  for (const auto& p : r) out.push_back({p.x(), p.y()});
  return out;
}

// The camera's true pointing at a target: the principal point then images the target.
TruePointing LookAt(const ScenarioCamera& cam, const Vec3& target, double zoom) {
  const Vec3 v = target - cam.enu;
  TruePointing p;
  p.azimuth_deg = std::atan2(v.x(), v.y()) / kDeg;
  p.depression_deg = std::atan2(-v.z(), v.head<2>().norm()) / kDeg;
  p.roll_deg = cam.truth.roll_deg;
  p.zoom = zoom;
  return p;
}

RenderOptions Exact() {
  RenderOptions o;
  o.noise = false;
  o.jpeg = false;
  o.truth_mask = true;
  return o;
}

// A scenario with its renderer (exact frames with the truth mask).
struct Site {
  explicit Site(const json& doc) : scenario(Parse(doc)), renderer(scenario, Exact()) {}
  Scenario scenario;
  Renderer renderer;
};

// The truth-mask class at the principal point of camera c looking at target.
int ClassAt(const Site& s, const ScenarioCamera& c, const Vec3& target, Clock::time_point t) {
  const RenderedFrame f = s.renderer.Render(c, LookAt(c, target, 1.0), t);
  const TrueIntrinsics k = TrueIntrinsicsAt(c, 1.0);
  return f.truth_mask.at<std::uint8_t>(static_cast<int>(std::lround(k.cy)),
                                       static_cast<int>(std::lround(k.cx)));
}

TEST(SurveyTruthTest, AbsentFieldsMeanAPerfectSurvey) {
  const Scenario s = Parse(Doc());
  EXPECT_TRUE(s.waterline.empty());
  EXPECT_EQ(&s.TrueWaterline(), &s.reservoir);
  for (const auto& g : s.gcps) EXPECT_EQ(g.truth_enu, g.enu);
  for (const auto& c : s.cameras) EXPECT_EQ(c.truth.k1_offset, 0.0);
  for (const auto& e : s.ice) {
    EXPECT_EQ(e.water_level_offset_m, 0.0);
    EXPECT_FALSE(e.gauge_up_m.has_value());
    EXPECT_EQ(s.GaugeUp(&e), s.surface_up_m);
    EXPECT_EQ(s.TrueSurfaceUp(&e), s.surface_up_m);
  }
}

TEST(SurveyTruthTest, FieldsAreParsedAndBadOnesNamed) {
  json d = Doc();
  d["truth"]["waterline"] = {{0, 0}, {10, 0}, {10, 10}};
  d["cameras"][1]["truth"]["k1_offset"] = 0.015;
  d["gcps"][2]["truth_enu"] = {1.0, 2.0, 3.0};
  d["ice"][1]["truth"]["water_level_offset_m"] = -0.3;
  d["ice"][1]["gauge_up_m"] = -0.29;
  const Scenario s = Parse(d);
  ASSERT_EQ(s.waterline.size(), 3u);
  EXPECT_EQ(&s.TrueWaterline(), &s.waterline);
  EXPECT_EQ(s.cameras[1].truth.k1_offset, 0.015);
  EXPECT_EQ(s.gcps[2].truth_enu, Vec3(1, 2, 3));
  EXPECT_EQ(s.gcps[1].truth_enu, s.gcps[1].enu);
  EXPECT_DOUBLE_EQ(s.TrueSurfaceUp(&s.ice[1]), s.surface_up_m - 0.3);
  EXPECT_DOUBLE_EQ(s.GaugeUp(&s.ice[1]), -0.29);
  EXPECT_EQ(s.GaugeUp(&s.ice[2]), s.surface_up_m);

  json bad = Doc();
  bad["truth"]["waterline"] = {{0, 0}, {1, 1}};
  EXPECT_EQ(ErrorOf(bad), "test.json: $.truth.waterline: expected at least 3 elements, got 2");
  bad = Doc();
  bad["cameras"][0]["truth"]["k1_offset"] = "x";
  EXPECT_EQ(ErrorOf(bad), "test.json: $.cameras[0].truth.k1_offset: expected a number, got \"x\"");
  bad = Doc();
  bad["gcps"][0]["truth_enu"] = {1, 2};
  EXPECT_EQ(ErrorOf(bad), "test.json: $.gcps[0].truth_enu: expected [e, n, up], got [1,2]");
  bad = Doc();
  bad["ice"][3]["truth"]["water_level_offset_m"] = nullptr;
  EXPECT_EQ(ErrorOf(bad),
            "test.json: $.ice[3].truth.water_level_offset_m: expected a number, got null");
  bad = Doc();
  bad["ice"][0]["gauge_up_m"] = true;
  EXPECT_EQ(ErrorOf(bad), "test.json: $.ice[0].gauge_up_m: expected a number, got true");
}

// The waterline 1 m outside the survey: 0.5 m beyond the surveyed shore is water (and, under a
// full ice cover, ice); 1.5 m beyond is land. Moved 1 m inside: 0.5 m inside the survey is
// land. Without the truth field the first point is land.
TEST(SurveyTruthTest, ShoreIsRenderedAtTheTrueWaterline) {
  json d = Doc();
  const Scenario survey = Parse(d);
  const Ring& r = survey.reservoir;
  const auto t_open = ParseIsoTime("2026-11-26T10:00:00Z");
  const double up = survey.surface_up_m;
  json out = d, in = d, cover = d;
  out["truth"]["waterline"] = RingJson(Offset(r, 1.0));
  in["truth"]["waterline"] = RingJson(Offset(r, -1.0));
  cover["truth"]["waterline"] = RingJson(Offset(r, 1.0));
  cover["ice"][0]["polygons"] = {{{{-1000, -1000}, {1000, -1000}, {1000, 1000}, {-1000, 1000}}}};
  const Site s_survey(d), s_out(out), s_in(in), s_cover(cover);
  int checked = 0;
  for (std::size_t i = 0; i < r.size(); i += 3) {
    const Vec2 mid = 0.5 * (r[i] + r[(i + 1) % r.size()]);
    const Vec2 n = EdgeNormal(r, i);
    // The camera farther from this edge sees it across the water.
    const ScenarioCamera& c = (survey.cameras[0].enu.head<2>() - mid).norm() >
                                      (survey.cameras[1].enu.head<2>() - mid).norm()
                                  ? survey.cameras[0]
                                  : survey.cameras[1];
    const auto at = [&](double d_out) {
      const Vec2 p = mid + d_out * n;
      return Vec3(p.x(), p.y(), up);
    };
    SCOPED_TRACE("edge " + std::to_string(i) + " from " + c.id);
    EXPECT_EQ(ClassAt(s_survey, c, at(0.5), t_open), kMaskLand);
    EXPECT_EQ(ClassAt(s_out, c, at(0.5), t_open), kMaskWater);
    EXPECT_EQ(ClassAt(s_out, c, at(1.5), t_open), kMaskLand);
    EXPECT_EQ(ClassAt(s_cover, c, at(0.5), t_open), kMaskIce);
    EXPECT_EQ(ClassAt(s_cover, c, at(1.5), t_open), kMaskLand);
    EXPECT_EQ(ClassAt(s_survey, c, at(-0.5), t_open), kMaskWater);
    EXPECT_EQ(ClassAt(s_in, c, at(-0.5), t_open), kMaskLand);
    ++checked;
  }
  EXPECT_GE(checked, 4);
}

// The water 0.5 m above surface_up_m in one epoch: the ray aimed at a point 1 m inland of the
// far shore, on the nominal plane, meets the raised plane metres earlier, over the water; aimed
// at the same point on the raised plane it sees land.
TEST(SurveyTruthTest, WaterPlaneIsAtTheEpochsTrueLevel) {
  json d = Doc();
  d["ice"][0]["truth"]["water_level_offset_m"] = 0.5;
  d["ice"][0]["gauge_up_m"] = 0.51;
  const Site nominal_site(Doc()), raised(d);
  const Scenario& nominal = nominal_site.scenario;
  const auto t = ParseIsoTime("2026-11-26T10:00:00Z");
  const Ring& r = nominal.reservoir;
  const ScenarioCamera& c = nominal.cameras[0];
  int checked = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Vec2 mid = 0.5 * (r[i] + r[(i + 1) % r.size()]);
    // Far shore, crossed by the line of sight at more than 30 deg.
    const Vec2 los = (mid - c.enu.head<2>()).normalized();
    if ((mid - c.enu.head<2>()).norm() < 150.0 || los.dot(EdgeNormal(r, i)) < 0.5) continue;
    const Vec2 p = mid + 1.0 * EdgeNormal(r, i);
    SCOPED_TRACE("edge " + std::to_string(i));
    EXPECT_EQ(ClassAt(nominal_site, c, Vec3(p.x(), p.y(), nominal.surface_up_m), t), kMaskLand);
    EXPECT_EQ(ClassAt(raised, c, Vec3(p.x(), p.y(), nominal.surface_up_m), t), kMaskWater);
    EXPECT_EQ(ClassAt(raised, c, Vec3(p.x(), p.y(), nominal.surface_up_m + 0.5), t), kMaskLand);
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

// A GCP whose true position is 0.3 m east of its survey: the board's marker is found at the
// principal point when the camera looks at the truth, and 0.3 m x f / range pixels off when it
// looks at the survey.
TEST(SurveyTruthTest, GcpBoardStandsAtItsTruePosition) {
  json d = Doc();
  const Scenario survey = Parse(d);
  const Vec3 enu = survey.gcps[3].enu;
  const Vec3 truth = enu + Vec3(0.3, 0.0, 0.0);
  d["gcps"][3]["truth_enu"] = {truth.x(), truth.y(), truth.z()};
  const Scenario s = Parse(d);
  ASSERT_EQ(MakeGcpBoards(s)[3].centre, truth);
  const ScenarioCamera& c = s.cameras[0];
  const auto t = ParseIsoTime("2026-11-26T10:00:00Z");
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const double zoom = 0.9;
  const TrueIntrinsics k = TrueIntrinsicsAt(c, zoom);
  const auto marker_centre = [&](const Vec3& aim) {
    const RenderedFrame f = RenderFrame(s, c, LookAt(c, aim, zoom), t, Exact());
    std::vector<int> ids;
    std::vector<std::vector<cv::Point2f>> corners;
    cv::aruco::detectMarkers(f.image, dict, corners, ids);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] != 3) continue;
      cv::Point2f m(0, 0);
      for (const auto& p : corners[i]) m += 0.25f * p;
      return Vec2(m.x - k.cx, m.y - k.cy);
    }
    ADD_FAILURE() << "marker 3 not found";
    return Vec2(1e9, 1e9);
  };
  EXPECT_LT(marker_centre(truth).norm(), 1.5);
  const Vec3 v = truth - c.enu;
  // The east offset seen across the line of sight.
  const double lateral = 0.3 * std::abs(v.y()) / v.head<2>().norm();
  const double expected_px = lateral * k.f_px / v.norm();
  ASSERT_GT(expected_px, 20.0);
  EXPECT_NEAR(marker_centre(enu).norm(), expected_px, 0.1 * expected_px);
}

TEST(SurveyTruthTest, LensK1IsTheDatasheetPlusTheOffset) {
  json d = Doc();
  d["cameras"][0]["truth"]["k1_offset"] = 0.02;
  const Scenario s = Parse(d), nominal = Parse(Doc());
  for (double z : {0.0, 0.3, 1.0}) {
    EXPECT_DOUBLE_EQ(TrueIntrinsicsAt(s.cameras[0], z).k1,
                     Interpolate(s.cameras[0].lens.k1, z) + 0.02);
    TruePointing p;
    p.zoom = z;
    EXPECT_DOUBLE_EQ(MakeCameraRays(s.cameras[0], p).k.k1,
                     MakeCameraRays(nominal.cameras[0], p).k.k1 + 0.02);
  }
  EXPECT_DOUBLE_EQ(TrueIntrinsicsAt(s.cameras[1], 0.0).k1, -0.28);
  // In a frame: a corner pixel's ray differs, the centre's does not.
  TruePointing p;
  p.azimuth_deg = 10.0;
  p.depression_deg = 3.0;
  p.zoom = 0.0;
  const CameraRays a = MakeCameraRays(s.cameras[0], p), b = MakeCameraRays(nominal.cameras[0], p);
  double xa, ya, xb, yb;
  a.Undistorted(0, 0, &xa, &ya);
  b.Undistorted(0, 0, &xb, &yb);
  EXPECT_GT(std::abs(xa - xb), 1e-3);
}

}  // namespace
}  // namespace icewatch::sim
