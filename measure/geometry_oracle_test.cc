// measure/ geometry against the independent oracle: the sim renderer's truth masks of the shared
// scenario (sim/ implements its own projection; DESIGN.md section 6). Uses the cameras' truth
// installation so that only the conventions and the mathematics are under test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "measure/edge_triangulation.h"
#include "measure/georef.h"
#include "measure/ptz_pose.h"
#include "measure/sim_camera_testing.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::measure {
namespace {

const char* kScenario = ICEWATCH_SHARED_DIR "/scenarios/reservoir-a.json";

using testing::LensOf;

struct Shot {
  CameraView view;
  cv::Mat1b truth;  // sim codes: 0 sky, 1 land, 2 water, 3 ice
  cv::Mat1b mask;   // measure codes: 0 other, 1 water, 2 ice
};

// Aims a camera (with its true installation) at a ground point and renders it noise-free.
Shot Render(const sim::Scenario& s, const sim::Renderer& renderer, const sim::ScenarioCamera& c,
            const Eigen::Vector2d& target, double gsd_m, sim::Clock::time_point t) {
  const MountOffsets mount = testing::TrueMount(c);
  const LensCalibration calib = testing::TrueLensCalibration(c);
  const LensDatasheet lens = LensOf(c);
  const AimResult aim =
      AimAtGroundPoint(c.enu, mount, lens, calib, {target.x(), target.y(), s.surface_up_m}, gsd_m);
  Shot shot;
  shot.view.center_in_enu = c.enu;
  shot.view.angles = ViewAnglesFromPtz(mount, aim.pan_deg, aim.tilt_deg);
  shot.view.intrinsics = IntrinsicsAtZoom(lens, calib, aim.zoom);
  sim::TruePointing p;
  p.azimuth_deg = RadToDeg(shot.view.angles.azimuth_rad);
  p.depression_deg = RadToDeg(shot.view.angles.depression_rad);
  p.roll_deg = c.truth.roll_deg;
  p.zoom = aim.zoom;
  sim::RenderOptions opt;
  opt.noise = false;
  opt.jpeg = false;
  const sim::RenderedFrame f = renderer.Render(c, p, t, opt);
  shot.truth = f.truth_mask;
  shot.mask = cv::Mat1b(shot.truth.size(), static_cast<unsigned char>(0));
  shot.mask.setTo(1, shot.truth == sim::kMaskWater);
  shot.mask.setTo(2, shot.truth == sim::kMaskIce);
  return shot;
}

bool InRing(const sim::Ring& ring, const Eigen::Vector2d& p) {
  bool in = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Eigen::Vector2d& a = ring[i];
    const Eigen::Vector2d& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

double DistanceToBoundary(const std::vector<sim::Polygon>& polys, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (const auto& poly : polys) {
    for (const auto& ring : poly) {
      for (size_t i = 0; i < ring.size(); ++i) {
        const Eigen::Vector2d a = ring[i], b = ring[(i + 1) % ring.size()];
        const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
        best = std::min(best, (a + t * (b - a) - p).norm());
      }
    }
  }
  return best;
}

bool IsIce(const sim::Scenario& s, const std::vector<sim::Polygon>& polys,
           const Eigen::Vector2d& p) {
  if (!InRing(s.reservoir, p)) return false;
  for (const auto& poly : polys) {
    if (!InRing(poly[0], p)) continue;
    bool in_hole = false;
    for (size_t h = 1; h < poly.size(); ++h) in_hole = in_hole || InRing(poly[h], p);
    if (!in_hole) return true;
  }
  return false;
}

// Sub-pixel ice/water transitions of a mask, column by column (row boundary between the two).
std::vector<EdgePolyline> ColumnEdges(const cv::Mat1b& mask) {
  EdgePolyline line;
  for (int c = 0; c < mask.cols; c += 4) {
    for (int r = 0; r + 1 < mask.rows; ++r) {
      const int a = mask(r, c), b = mask(r + 1, c);
      if ((a == 1 && b == 2) || (a == 2 && b == 1)) line.points.emplace_back(c, r + 0.5);
    }
  }
  line.confidence.assign(line.points.size(), 1.0);
  return {line};
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

class GeometryOracle : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new sim::Scenario(sim::LoadScenario(kScenario));
    renderer_ = new sim::Renderer(*scenario_);
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete scenario_;
  }
  // The epoch with one large floe (grey ice, December).
  const sim::IceEpoch& Epoch() const {
    for (const auto& e : scenario_->ice) {
      if (e.polygons.size() == 1 && e.truth_area_m2 > 10000) return e;
    }
    return scenario_->ice.front();
  }
  Eigen::Vector2d FloeCentroid() const {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    const auto& ring = Epoch().polygons[0][0];
    for (const auto& v : ring) c += v;
    return c / static_cast<double>(ring.size());
  }
  static sim::Scenario* scenario_;
  static sim::Renderer* renderer_;
};
sim::Scenario* GeometryOracle::scenario_ = nullptr;
sim::Renderer* GeometryOracle::renderer_ = nullptr;

TEST_F(GeometryOracle, GroundPointsProjectOntoTheirClass) {
  const auto& epoch = Epoch();
  const auto t = epoch.from + std::chrono::hours(1);
  for (const auto& cam : scenario_->cameras) {
    const Shot shot = Render(*scenario_, *renderer_, cam, FloeCentroid(), 0.12, t);
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> ue(-150, 150), un(-120, 200);
    int tested = 0, agree = 0;
    for (int i = 0; i < 20000 && tested < 400; ++i) {
      const Eigen::Vector2d g(ue(rng), un(rng));
      if (!InRing(scenario_->reservoir, g)) continue;
      if (DistanceToBoundary(epoch.polygons, g) < 2.0) continue;
      // Keep away from the shoreline too.
      sim::Polygon shore = {scenario_->reservoir};
      if (DistanceToBoundary({shore}, g) < 2.0) continue;
      const Projection p = PixelFromEnuPoint(shot.view, {g.x(), g.y(), scenario_->surface_up_m});
      if (!p.ok()) continue;
      const int u = static_cast<int>(std::lround(p.pixel.x()));
      const int v = static_cast<int>(std::lround(p.pixel.y()));
      ++tested;
      const int expected = IsIce(*scenario_, epoch.polygons, g) ? sim::kMaskIce : sim::kMaskWater;
      agree += shot.truth(v, u) == expected;
    }
    EXPECT_GT(tested, 100) << cam.id;
    EXPECT_EQ(agree, tested) << cam.id;
  }
}

TEST_F(GeometryOracle, StereoEdgeMatchesTruthPolygon) {
  const auto& epoch = Epoch();
  const auto t = epoch.from + std::chrono::hours(1);
  ASSERT_GE(scenario_->cameras.size(), 2u);
  // Aim both cameras at the floe's edge point nearest to the baseline's midpoint, at 5 cm/px.
  const Eigen::Vector2d mid =
      0.5 * (scenario_->cameras[0].enu.head<2>() + scenario_->cameras[1].enu.head<2>());
  Eigen::Vector2d target = epoch.polygons[0][0][0];
  for (const auto& v : epoch.polygons[0][0]) {
    if ((v - mid).norm() < (target - mid).norm()) target = v;
  }
  const Shot a = Render(*scenario_, *renderer_, scenario_->cameras[0], target, 0.05, t);
  const Shot b = Render(*scenario_, *renderer_, scenario_->cameras[1], target, 0.05, t);
  ViewErrorModel exact;
  exact.bearing_deg = exact.depression_deg = exact.height_m = 0.0;
  const TriangulatedEdge e = TriangulateEdge(ColumnEdges(a.mask), a.view, exact, b.view, exact,
                                             b.mask, scenario_->surface_up_m);
  std::vector<double> stereo, mono;
  for (const auto& line : e.polylines) {
    for (const auto& p : line) {
      const double d = DistanceToBoundary(epoch.polygons, p.point_en);
      (p.source == EdgePointSource::kStereo ? stereo : mono).push_back(d);
    }
  }
  ASSERT_GT(stereo.size(), 50u);
  const double median = Median(stereo);
  std::printf(
      "oracle: %zu stereo points, median distance to the truth edge %.3f m; %zu mono "
      "(median %.3f m); depression correction %.4f deg\n",
      stereo.size(), median, mono.size(), Median(mono), RadToDeg(e.depression_correction_a_rad));
  // Measured 0.009 m at 5 cm/px (exact poses); the error model allows ~0.1 m where the edge
  // faces both cameras (r^2/(H fy) * 0.3 px).
  EXPECT_LT(median, 0.05);
  EXPECT_NEAR(e.depression_correction_a_rad, 0.0, DegToRad(0.01));
}

}  // namespace
}  // namespace icewatch::measure
