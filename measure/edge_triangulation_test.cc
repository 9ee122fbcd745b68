#include "measure/edge_triangulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "measure/disc_scene_testing.h"

namespace icewatch::measure {
namespace {

// Two cameras 150 m apart, 10 m above the surface, looking at an ice disc ~250 m out.
const Eigen::Vector2d kDiscCentre(0.0, 250.0);
constexpr double kDiscRadius = 30.0;

CameraView MakeView(const Eigen::Vector3d& centre, const Eigen::Vector2d& target) {
  CameraView v = testing::AimedView(centre, target);
  v.angles.roll_rad = DegToRad(0.2);
  v.intrinsics.width = 1280;
  v.intrinsics.height = 540;
  v.intrinsics.fx = v.intrinsics.fy = 5000.0;  // ~5 cm/px at 250 m
  v.intrinsics.cx = 639.5 + 3.0;
  v.intrinsics.cy = 269.5 - 2.0;
  v.intrinsics.k1 = -0.02;
  return v;
}

double EdgeError(const TriangulatedEdgePoint& p) {
  return std::abs((p.point_en - kDiscCentre).norm() - kDiscRadius);
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

class EdgeTriangulationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    a_ = MakeView({-75, 0, 10}, kDiscCentre);
    b_ = MakeView({75, 0, 10}, kDiscCentre);
    mask_b_ = testing::DiscMask(b_, kDiscCentre, kDiscRadius);
    edges_a_ = testing::DiscEdge(a_, kDiscCentre, kDiscRadius, 180);  // the near half
    ASSERT_GT(edges_a_[0].points.size(), 150u);
  }
  CameraView a_, b_;
  cv::Mat1b mask_b_;
  std::vector<EdgePolyline> edges_a_;
};

// Normal error of a fix and its predicted sigma along the true edge normal.
struct NormalError {
  double error_m;
  double sigma_m;
};
NormalError NormalErrorOf(const TriangulatedEdgePoint& p) {
  const Eigen::Vector2d n = (p.point_en - kDiscCentre).normalized();
  return {(p.point_en - kDiscCentre).norm() - kDiscRadius, std::sqrt(n.dot(p.covariance * n))};
}

TEST_F(EdgeTriangulationTest, ExactGeometryMatchesErrorModel) {
  // Exact poses: only the mask's pixel quantisation remains (~0.3 px).
  ViewErrorModel exact;
  exact.bearing_deg = exact.depression_deg = exact.height_m = 0.0;
  const TriangulatedEdge e = TriangulateEdge(edges_a_, a_, exact, b_, exact, mask_b_, 0.0);
  ASSERT_EQ(e.polylines.size(), 1u);
  EXPECT_GT(e.stereo_points, 150);
  std::vector<double> errors, normalised;
  for (const auto& p : e.polylines[0]) {
    if (p.source != EdgePointSource::kStereo) continue;
    const NormalError ne = NormalErrorOf(p);
    errors.push_back(std::abs(ne.error_m));
    normalised.push_back(std::abs(ne.error_m) / ne.sigma_m);
    EXPECT_GT(p.gamma_deg, 2.0);
  }
  // Binary-mask rows limit the edge where it faces both cameras (DESIGN.md section 3: radial
  // precision r^2/(H fy) * 0.3 px ~ 0.3 m here); elsewhere the bearings give centimetres.
  EXPECT_LT(Percentile(errors, 0.5), 0.10);
  EXPECT_LT(Percentile(errors, 0.95), 0.6);
  EXPECT_LT(Percentile(normalised, 0.5), 1.0);
  EXPECT_LT(Percentile(normalised, 0.95), 3.0);
  EXPECT_NEAR(e.depression_correction_a_rad, 0.0, DegToRad(0.005));
}

TEST_F(EdgeTriangulationTest, StereoSurvivesDepressionErrorOfA) {
  CameraView believed_a = a_;
  believed_a.angles.depression_rad += DegToRad(0.2);  // A thinks it looks lower than it does
  ViewErrorModel err_a;
  err_a.depression_deg = 0.2;
  const TriangulatedEdge e = TriangulateEdge(edges_a_, believed_a, err_a, b_, {}, mask_b_, 0.0);
  std::vector<double> stereo, mono_shift;
  for (const auto& p : e.polylines[0]) {
    if (p.source == EdgePointSource::kStereo) stereo.push_back(EdgeError(p));
    mono_shift.push_back(std::abs(p.mono_range_m - p.stereo_range_m));
  }
  EXPECT_GT(e.stereo_points, 150);
  EXPECT_LT(Percentile(stereo, 0.5), 0.15);
  // The monocular ranges are metres off (r^2/H * 0.2 deg ~ 20 m at 240 m) ...
  EXPECT_GT(Percentile(mono_shift, 0.5), 10.0);
  // ... and the anchors recover the depression error.
  EXPECT_NEAR(e.depression_correction_a_rad, DegToRad(-0.2), DegToRad(0.01));
}

TEST_F(EdgeTriangulationTest, LawOfSinesReferenceMode) {
  EdgeTriangulationOptions opt;
  opt.method = TriangulationMethod::kLawOfSines;
  const TriangulatedEdge e = TriangulateEdge(edges_a_, a_, {}, b_, {}, mask_b_, 0.0, opt);
  std::vector<double> errors;
  for (const auto& p : e.polylines[0]) {
    if (p.source == EdgePointSource::kStereo) errors.push_back(EdgeError(p));
  }
  ASSERT_GT(errors.size(), 150u);
  // Pixel yaw ignores the 2.3 deg depression and the roll: worse than the exact model, still
  // metre-level here.
  EXPECT_LT(Percentile(errors, 0.5), 1.5);
  EXPECT_GT(Percentile(errors, 0.5), 0.05);
}

TEST_F(EdgeTriangulationTest, MonoFallbackWhenBSeesNothing) {
  const cv::Mat1b empty_b(mask_b_.size(), static_cast<unsigned char>(0));
  TriangulatedEdge e = TriangulateEdge(edges_a_, a_, {}, b_, {}, empty_b, 0.0);
  EXPECT_EQ(e.stereo_points, 0);
  EXPECT_GT(e.mono_points, 150);
  for (const auto& p : e.polylines[0]) {
    EXPECT_EQ(p.source, EdgePointSource::kMono);
    EXPECT_LT(EdgeError(p), 0.02);  // exact pose: mono is exact too
    // Mono radial uncertainty dominates: r^2/(H fy) * 0.3 px ~ 0.7 m.
    EXPECT_GT(std::sqrt(p.covariance.trace()), 0.3);
  }
  EdgeTriangulationOptions opt;
  opt.allow_mono_fallback = false;
  e = TriangulateEdge(edges_a_, a_, {}, b_, {}, empty_b, 0.0, opt);
  EXPECT_EQ(e.mono_points, 0);
  EXPECT_GT(e.dropped_points, 150);
}

TEST_F(EdgeTriangulationTest, StereoWeightsBeatMono) {
  const TriangulatedEdge e = TriangulateEdge(edges_a_, a_, {}, b_, {}, mask_b_, 0.0);
  const cv::Mat1b empty_b(mask_b_.size(), static_cast<unsigned char>(0));
  const TriangulatedEdge m = TriangulateEdge(edges_a_, a_, {}, b_, {}, empty_b, 0.0);
  // On the disc's flank (edge oblique to both lines of sight) the bearings carry the fix.
  EXPECT_GT(e.polylines[0][20].weight, 5 * m.polylines[0][20].weight);
  EXPECT_GT(m.polylines[0][20].covariance.trace(), 25 * e.polylines[0][20].covariance.trace());
}

TEST_F(EdgeTriangulationTest, BadInputs) {
  const cv::Mat1b small(10, 10, static_cast<unsigned char>(1));
  EXPECT_THROW(TriangulateEdge(edges_a_, a_, {}, b_, {}, small, 0.0), std::invalid_argument);
  EdgeTriangulationOptions opt;
  opt.step_px = 0.0;
  EXPECT_THROW(TriangulateEdge(edges_a_, a_, {}, b_, {}, mask_b_, 0.0, opt), std::invalid_argument);
  // Edge pixels above the horizon are dropped, not ranged.
  EdgePolyline sky;
  sky.points = {{480, 0}};
  const TriangulatedEdge e = TriangulateEdge({sky}, a_, {}, b_, {}, mask_b_, 0.0);
  EXPECT_EQ(e.dropped_points, 1);
}

TEST_F(EdgeTriangulationTest, AMaskIndicatorBuiltOnceGivesTheMasksResult) {
  const MaskIndicator indicator(mask_b_, {});
  ASSERT_FALSE(indicator.empty());
  const TriangulatedEdge from_mask = TriangulateEdge(edges_a_, a_, {}, b_, {}, mask_b_, 0.0);
  // Twice against the same indicator: it is not used up by a call.
  for (int round = 0; round < 2; ++round) {
    const TriangulatedEdge e = TriangulateEdge(edges_a_, a_, {}, b_, {}, indicator, 0.0, {});
    ASSERT_EQ(e.stereo_points, from_mask.stereo_points);
    ASSERT_GT(e.stereo_points, 150);
    ASSERT_EQ(e.polylines.size(), from_mask.polylines.size());
    for (std::size_t i = 0; i < e.polylines[0].size(); ++i) {
      EXPECT_EQ(e.polylines[0][i].point_en, from_mask.polylines[0][i].point_en) << i;
    }
    EXPECT_EQ(e.depression_correction_a_rad, from_mask.depression_correction_a_rad);
  }
  // An indicator smoothed with other sigmas than the options say is refused, not used.
  EdgeTriangulationOptions wider;
  wider.mask_sigma_px = 2.0;
  EXPECT_THROW(TriangulateEdge(edges_a_, a_, {}, b_, {}, indicator, 0.0, wider),
               std::invalid_argument);
  // So is one of another image size than camera B's.
  const MaskIndicator small(cv::Mat1b(10, 10, static_cast<unsigned char>(1)), {});
  EXPECT_THROW(TriangulateEdge(edges_a_, a_, {}, b_, {}, small, 0.0, {}), std::invalid_argument);
  // An empty indicator is no mask: monocular points only.
  const TriangulatedEdge mono = TriangulateEdge(edges_a_, a_, {}, b_, {}, MaskIndicator(), 0.0, {});
  EXPECT_EQ(mono.stereo_points, 0);
  EXPECT_GT(mono.mono_points, 150);
}

}  // namespace
}  // namespace icewatch::measure
