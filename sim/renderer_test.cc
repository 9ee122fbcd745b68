// The renderer checked against an independent camera model written here (Eigen rotations and a
// fixed-point undistortion, not the renderer's lookup tables), and the truth mask against the
// image: horizon row, GCP ArUco corners at the predicted pixels, ice brightness per surface.
#include "sim/renderer.h"

#include <cmath>
#include <fstream>
#include <numbers>
#include <thread>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/bev_raster.h"
#include "sim/scene_objects.h"

namespace icewatch::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kPath = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

// The test's own camera: DESIGN.md section 2, composed from rotations.
struct TestCamera {
  Eigen::Matrix3d enu_from_cam;
  Eigen::Vector3d centre;
  double f, cx, cy, k1, k2;

  TestCamera(const ScenarioCamera& cam, const TruePointing& p) : centre(cam.enu) {
    Eigen::Matrix3d base;  // az = 0, depression = 0: x -> east, y -> down, z -> north
    base.col(0) = Eigen::Vector3d::UnitX();
    base.col(1) = -Eigen::Vector3d::UnitZ();
    base.col(2) = Eigen::Vector3d::UnitY();
    enu_from_cam = Eigen::AngleAxisd(-p.azimuth_deg * kDeg, Eigen::Vector3d::UnitZ()) * base *
                   Eigen::AngleAxisd(-p.depression_deg * kDeg, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(p.roll_deg * kDeg, Eigen::Vector3d::UnitZ());
    f = Interpolate(cam.lens.zoom_curve_mm, p.zoom) * cam.truth.focal_scale /
        (cam.sensor.pixel_um * 1e-3);
    cx = (cam.sensor.width - 1) / 2.0 + cam.truth.principal_offset_px.x();
    cy = (cam.sensor.height - 1) / 2.0 + cam.truth.principal_offset_px.y();
    k1 = Interpolate(cam.lens.k1, p.zoom);
    k2 = Interpolate(cam.lens.k2, p.zoom);
  }
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_enu) const {
    const Eigen::Vector3d q = enu_from_cam.transpose() * (point_in_enu - centre);
    const double x = q.x() / q.z(), y = q.y() / q.z();
    const double r2 = x * x + y * y;
    const double d = 1.0 + k1 * r2 + k2 * r2 * r2;
    return {f * x * d + cx, f * y * d + cy};
  }
  Eigen::Vector3d Ray(double u, double v) const {
    const double xd = (u - cx) / f, yd = (v - cy) / f;
    double x = xd, y = yd;
    for (int i = 0; i < 100; ++i) {
      const double r2 = x * x + y * y;
      const double d = 1.0 + k1 * r2 + k2 * r2 * r2;
      x = xd / d;
      y = yd / d;
    }
    return enu_from_cam * Eigen::Vector3d(x, y, 1.0);
  }
};

TruePointing LookAt(const ScenarioCamera& cam, const Eigen::Vector3d& target, double zoom) {
  const Eigen::Vector3d v = target - cam.enu;
  TruePointing p;
  p.azimuth_deg = std::atan2(v.x(), v.y()) / kDeg;
  p.depression_deg = std::atan2(-v.z(), std::hypot(v.x(), v.y())) / kDeg;
  p.roll_deg = cam.truth.roll_deg;
  p.zoom = zoom;
  return p;
}

RenderOptions Exact() {
  RenderOptions o;
  o.noise = false;
  o.jpeg = false;
  return o;
}

class RendererTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new Scenario(LoadScenario(kPath));
    renderer_ = new Renderer(*scenario_, Exact());
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete scenario_;
  }
  static Scenario* scenario_;
  static Renderer* renderer_;
};
Scenario* RendererTest::scenario_ = nullptr;
Renderer* RendererTest::renderer_ = nullptr;

TEST_F(RendererTest, HorizonRowMatchesClosedForm) {
  const ScenarioCamera& cam = scenario_->cameras[0];
  for (const double zoom : {0.0, 0.4}) {
    TruePointing p{35.0, zoom == 0.0 ? 4.0 : 0.5, 1.5, zoom};  // strong roll: tests its sign
    const RenderedFrame f = renderer_->Render(cam, p, ParseIsoTime("2026-12-06T10:00:00Z"));
    ASSERT_EQ(f.image.size(), cv::Size(1920, 1080));
    ASSERT_EQ(f.truth_mask.type(), CV_8U);
    const TestCamera tc(cam, p);
    for (const int u : {100, 500, 960, 1400, 1820}) {
      // Closed form: the row where the ray's up component crosses zero (bisection in v).
      double lo = 0.0, hi = 1079.0;
      ASSERT_GT(tc.Ray(u, lo).z(), 0.0);
      ASSERT_LT(tc.Ray(u, hi).z(), 0.0);
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (tc.Ray(u, mid).z() > 0.0 ? lo : hi) = mid;
      }
      int first_ground = 0;
      while (first_ground < 1080 && f.truth_mask.at<std::uint8_t>(first_ground, u) == kMaskSky) {
        ++first_ground;
      }
      EXPECT_NEAR(first_ground, std::ceil(lo), 1.0) << "zoom " << zoom << " column " << u;
    }
  }
}

TEST_F(RendererTest, GcpMarkerDetectedAtPredictedPixels) {
  const ScenarioCamera& cam = scenario_->cameras[0];
  const std::vector<GcpBoard> boards = MakeGcpBoards(*scenario_);
  const int index = 0;  // gcp-1, ~97 m from cam-west
  const Eigen::Vector3d gcp = scenario_->gcps[index].enu;
  TruePointing p = LookAt(cam, gcp, 0.5);
  p.azimuth_deg -= 2.0;    // the GCP lands right of the centre ...
  p.depression_deg += 1.0;  // ... and above it, where distortion matters
  RenderOptions options = Exact();
  options.jpeg = true;  // a detector must cope with compression artefacts
  const RenderedFrame f = renderer_->Render(cam, p, ParseIsoTime("2026-12-06T10:00:00Z"), options);
  const TestCamera tc(cam, p);
  const Eigen::Vector2d predicted = tc.Project(gcp);
  ASSERT_GT(predicted.x(), 1200);
  ASSERT_LT(predicted.y(), 400);

  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(f.image, dict, corners, ids, params);
  auto it = std::find(ids.begin(), ids.end(), index);
  ASSERT_NE(it, ids.end()) << "marker " << index << " not detected; found " << ids.size();
  const auto& c = corners[it - ids.begin()];
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d want = tc.Project(boards[index].MarkerCorner(k));
    EXPECT_NEAR(c[k].x, want.x(), 0.5) << "corner " << k;
    EXPECT_NEAR(c[k].y, want.y(), 0.5) << "corner " << k;
    mean += Eigen::Vector2d(c[k].x, c[k].y) / 4.0;
  }
  EXPECT_NEAR(mean.x(), predicted.x(), 1.0);
  EXPECT_NEAR(mean.y(), predicted.y(), 1.0);
  const double side = std::hypot(c[1].x - c[0].x, c[1].y - c[0].y);
  EXPECT_GT(side, 60.0);
  EXPECT_EQ(f.truth_mask.at<std::uint8_t>(static_cast<int>(predicted.y()),
                                           static_cast<int>(predicted.x())),
            kMaskLand);
}

double MinEdgeDistance(const std::vector<const Ring*>& rings, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (const Ring* r : rings) {
    for (std::size_t i = 0; i < r->size(); ++i) {
      const Eigen::Vector2d a = (*r)[i], b = (*r)[(i + 1) % r->size()];
      const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a + t * (b - a) - p).norm());
    }
  }
  return best;
}

TEST_F(RendererTest, MaskClassesMatchGroundTruthPerPixel) {
  const ScenarioCamera& cam = scenario_->cameras[1];
  const auto t = ParseIsoTime("2026-12-21T10:00:00Z");  // snow, large polygons
  const IceEpoch* epoch = scenario_->IceAt(t);
  ASSERT_NE(epoch, nullptr);
  const TruePointing p{330.0, 5.0, cam.truth.roll_deg, 0.0};
  const RenderedFrame f = renderer_->Render(cam, p, t);
  const TestCamera tc(cam, p);
  std::vector<const Ring*> edges{&scenario_->reservoir};
  for (const auto& poly : epoch->polygons) {
    for (const auto& ring : poly) edges.push_back(&ring);
  }
  int checked = 0, mismatched = 0, counts[4] = {0, 0, 0, 0};
  for (int v = 3; v < 1080; v += 23) {
    for (int u = 5; u < 1920; u += 37) {
      const Eigen::Vector3d d = tc.Ray(u, v);
      if (d.z() >= -1e-4) continue;
      const Eigen::Vector3d g = cam.enu + d * ((scenario_->surface_up_m - cam.enu.z()) / d.z());
      const Eigen::Vector2d en = g.head<2>();
      if (MinEdgeDistance(edges, en) < 0.3) continue;  // too close to an edge to call
      std::uint8_t want = kMaskLand;
      if (PointInRing(scenario_->reservoir, en)) {
        want = PointInIce(epoch->polygons, en) ? kMaskIce : kMaskWater;
      }
      ++counts[want];
      ++checked;
      if (f.truth_mask.at<std::uint8_t>(v, u) != want) ++mismatched;
    }
  }
  EXPECT_GT(checked, 800);
  EXPECT_GT(counts[kMaskIce], 50);
  EXPECT_GT(counts[kMaskWater], 20);
  EXPECT_GT(counts[kMaskLand], 20);
  EXPECT_LE(mismatched, checked / 200) << mismatched << " of " << checked;  // objects only
}

cv::Scalar MeanOver(const RenderedFrame& f, std::uint8_t cls) {
  cv::Mat m = f.truth_mask == cls;
  cv::erode(m, m, cv::Mat(), cv::Point(-1, -1), 4);  // away from edges and slush
  cv::Mat grey;
  cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
  return cv::mean(grey, m);
}

TEST_F(RendererTest, IceBrightnessFollowsTheSurfaceType) {
  const ScenarioCamera& cam = scenario_->cameras[0];
  const TruePointing p{330.0, 6.0, cam.truth.roll_deg, 0.0};  // the grey shore ice in the west
  const RenderedFrame grey = renderer_->Render(cam, p, ParseIsoTime("2026-12-06T10:00:00Z"));
  const TruePointing q{20.0, 5.0, cam.truth.roll_deg, 0.0};
  const RenderedFrame snow = renderer_->Render(cam, q, ParseIsoTime("2026-12-21T10:00:00Z"));

  std::ifstream in(kPath);
  auto doc = nlohmann::json::parse(in);
  doc["ice"][1]["surface"] = "clear";
  const Scenario clear_scenario = ParseScenario(doc.dump(), "clear.json");
  const Renderer clear_renderer(clear_scenario, Exact());
  const RenderedFrame clear =
      clear_renderer.Render(clear_scenario.cameras[0], p, ParseIsoTime("2026-12-06T10:00:00Z"));

  const double g = MeanOver(grey, kMaskIce)[0];
  const double s = MeanOver(snow, kMaskIce)[0];
  const double c = MeanOver(clear, kMaskIce)[0];
  const double water = MeanOver(grey, kMaskWater)[0];
  EXPECT_GT(s, 180.0);
  EXPECT_GT(g, 110.0);
  EXPECT_LT(g, s - 30.0);
  EXPECT_LT(c, 110.0);
  EXPECT_LT(c, g - 40.0);
  EXPECT_LT(water, g - 20.0);
  // Same geometry, same mask: only the appearance changed.
  EXPECT_EQ(cv::countNonZero(grey.truth_mask != clear.truth_mask), 0);
  // Sensible class fractions for a view across the reservoir.
  const double n = static_cast<double>(grey.truth_mask.total());
  EXPECT_GT(cv::countNonZero(grey.truth_mask == kMaskSky) / n, 0.15);
  EXPECT_GT(cv::countNonZero(grey.truth_mask == kMaskIce) / n, 0.02);
  EXPECT_GT(cv::countNonZero(grey.truth_mask == kMaskWater) / n, 0.1);
}

TEST_F(RendererTest, NoiseHasTheScenarioSigmaAndFramesAreDeterministic) {
  const ScenarioCamera& cam = scenario_->cameras[0];
  const TruePointing p{20.0, 5.0, 0.0, 0.2};
  const auto t = ParseIsoTime("2026-12-06T10:00:00Z");
  const RenderedFrame a = renderer_->Render(cam, p, t);
  const RenderedFrame b = renderer_->Render(cam, p, t);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  RenderOptions noisy = Exact();
  noisy.noise = true;
  const RenderedFrame n = renderer_->Render(cam, p, t, noisy);
  cv::Mat diff;
  a.image.convertTo(diff, CV_32F);
  cv::Mat nf;
  n.image.convertTo(nf, CV_32F);
  diff = nf - diff;
  cv::Mat valid = (a.image > 10) & (a.image < 245);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff.reshape(1), mean, sd, valid.reshape(1));
  EXPECT_NEAR(sd[0], scenario_->appearance.noise_sigma, 0.25);
  EXPECT_NEAR(mean[0], 0.0, 0.1);
  const RenderedFrame later = renderer_->Render(cam, p, t + std::chrono::milliseconds(200), noisy);
  EXPECT_GT(cv::norm(later.image, n.image, cv::NORM_L1), 0.0);
}

TEST_F(RendererTest, TwoCamerasRenderInParallelLikeInSequence) {
  const auto t = ParseIsoTime("2027-01-12T09:00:00Z");  // an epoch not cached yet, with fog
  const TruePointing pw{20.0, 4.0, 0.0, 0.1}, pe{340.0, 4.0, 0.0, 0.1};
  RenderedFrame w, e;
  std::thread tw([&] { w = renderer_->Render(scenario_->cameras[0], pw, t); });
  std::thread te([&] { e = renderer_->Render(scenario_->cameras[1], pe, t); });
  tw.join();
  te.join();
  const RenderedFrame w2 = renderer_->Render(scenario_->cameras[0], pw, t);
  const RenderedFrame e2 = renderer_->Render(scenario_->cameras[1], pe, t);
  EXPECT_EQ(cv::norm(w.image, w2.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(e.image, e2.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(w.ice_epoch, 3);
}

TEST(TruePointingTest, AppliesMountTruth) {
  const Scenario s = LoadScenario(kPath);
  const ScenarioCamera& east = s.cameras[1];  // pan zero 357.5, tilt offset -0.2, roll -0.1
  const TruePointing p = TruePointingFor(east, PtzPose{5.0, 3.0, 0.3}, PointingError{0.01, -0.02});
  EXPECT_NEAR(p.azimuth_deg, 2.51, 1e-9);  // wrapped into [0, 360)
  EXPECT_NEAR(p.depression_deg, 2.78, 1e-9);
  EXPECT_NEAR(p.roll_deg, -0.1, 1e-12);
  EXPECT_NEAR(p.zoom, 0.3, 1e-12);
  const TrueIntrinsics k = TrueIntrinsicsAt(east, 0.0);
  EXPECT_NEAR(k.f_px, 4.8 * 0.991 / 2.9e-3, 1e-9);
  EXPECT_NEAR(k.cx, 959.5 - 1.5, 1e-12);
  EXPECT_NEAR(k.cy, 539.5 + 2.4, 1e-12);
}

}  // namespace
}  // namespace icewatch::sim
