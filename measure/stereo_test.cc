#include "measure/stereo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace icewatch::measure {
namespace {

double Deg(double d) { return d * std::numbers::pi / 180.0; }
double Azimuth(const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  const Eigen::Vector2d d = to - from;
  return std::atan2(d.x(), d.y());
}

TEST(Stereo, LawOfSinesSyntheticTriangle) {
  // B at (0,0), D at (150,0), O at (40, 260).
  const Eigen::Vector2d b(0, 0), d(150, 0), o(40, 260);
  const double alpha = std::acos((d - b).normalized().dot((o - b).normalized()));
  const double beta = std::acos((b - d).normalized().dot((o - d).normalized()));
  const LawOfSinesResult r = LawOfSines(150.0, alpha, beta);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_NEAR(r.range_from_first_m, (o - b).norm(), 1e-9);
  EXPECT_NEAR(r.range_from_second_m, (o - d).norm(), 1e-9);
}

TEST(Stereo, LawOfSinesDegenerate) {
  EXPECT_FALSE(LawOfSines(150.0, Deg(90), Deg(90)).ok);   // parallel
  EXPECT_FALSE(LawOfSines(150.0, Deg(100), Deg(85)).ok);  // meet behind
  EXPECT_FALSE(LawOfSines(0.0, Deg(60), Deg(60)).ok);
  EXPECT_FALSE(LawOfSines(150.0, Deg(-5), Deg(60)).ok);
}

TEST(Stereo, DrmsBoundDesignExample) {
  // Baseline 150 m, target 300 m out on the midline.
  const double r = std::hypot(75.0, 300.0);
  const double gamma = 2 * std::atan(75.0 / 300.0);
  EXPECT_NEAR(gamma * 180 / std::numbers::pi, 28.1, 0.05);
  EXPECT_NEAR(DrmsBound(r, Deg(0.1), r, Deg(0.1), gamma), 1.62, 0.005);
  EXPECT_NEAR(DrmsBound(r, Deg(0.01), r, Deg(0.01), gamma), 0.16, 0.005);
}

TEST(Stereo, IntersectionExactAndCovarianceMatchesBound) {
  const Eigen::Vector2d a(-75, 0), b(75, 0), o(0, 300);
  const std::vector<GroundRay> rays = {{a, Azimuth(a, o), Deg(0.1)}, {b, Azimuth(b, o), Deg(0.1)}};
  const RayIntersection x = IntersectGroundRays(rays);
  ASSERT_TRUE(x.ok) << x.failure;
  EXPECT_NEAR((x.point_en - o).norm(), 0.0, 1e-9);
  EXPECT_NEAR(x.ranges_m[0], (o - a).norm(), 1e-9);
  EXPECT_NEAR(x.drms_m, 1.62, 0.005);
  const double gamma = 2 * std::atan(75.0 / 300.0);
  EXPECT_NEAR(x.gamma_rad, gamma, 1e-12);
  // Along-midline variance dominates (the rays cross at a shallow angle).
  EXPECT_GT(x.covariance(1, 1), 10 * x.covariance(0, 0));
}

TEST(Stereo, CovarianceMatchesMonteCarlo) {
  const Eigen::Vector2d a(0, 0), b(150, 20), o(60, 240);
  const double sa = Deg(0.05), sb = Deg(0.08);
  const RayIntersection truth =
      IntersectGroundRays({{a, Azimuth(a, o), sa}, {b, Azimuth(b, o), sb}});
  ASSERT_TRUE(truth.ok);
  std::mt19937 rng(42);
  std::normal_distribution<double> na(0, sa), nb(0, sb);
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const RayIntersection x =
        IntersectGroundRays({{a, Azimuth(a, o) + na(rng), sa}, {b, Azimuth(b, o) + nb(rng), sb}});
    ASSERT_TRUE(x.ok);
    const Eigen::Vector2d e = x.point_en - o;
    cov += e * e.transpose() / n;
  }
  EXPECT_NEAR(std::sqrt(cov.trace()), truth.drms_m, 0.05 * truth.drms_m);
  EXPECT_NEAR(cov(0, 1), truth.covariance(0, 1), 0.1 * std::abs(truth.covariance(0, 1)) + 1e-3);
}

TEST(Stereo, IntersectionDegenerate) {
  const Eigen::Vector2d a(0, 0), b(100, 0);
  // Parallel.
  RayIntersection x = IntersectGroundRays({{a, 0.0, 0.001}, {b, 0.0, 0.001}});
  EXPECT_FALSE(x.ok);
  EXPECT_NE(x.failure.find("parallel"), std::string::npos) << x.failure;
  // Meeting behind: the lines cross north of the baseline, both rays point south.
  x = IntersectGroundRays({{a, Deg(180 + 30), 0.001}, {b, Deg(180 - 30), 0.001}});
  EXPECT_FALSE(x.ok);
  EXPECT_NE(x.failure.find("behind"), std::string::npos) << x.failure;
  // One ray only.
  EXPECT_FALSE(IntersectGroundRays({{a, 0.0, 0.001}}).ok);
}

TEST(Stereo, ThreeRaysLeastSquares) {
  const Eigen::Vector2d o(10, 200);
  std::vector<GroundRay> rays;
  for (const Eigen::Vector2d& c :
       {Eigen::Vector2d(-100, 0), Eigen::Vector2d(0, -10), Eigen::Vector2d(120, 5)}) {
    rays.push_back({c, Azimuth(c, o), Deg(0.01)});
  }
  const RayIntersection x = IntersectGroundRays(rays);
  ASSERT_TRUE(x.ok);
  EXPECT_NEAR((x.point_en - o).norm(), 0, 1e-9);
  EXPECT_EQ(x.ranges_m.size(), 3u);
}

TEST(Stereo, PrecisionFormulas) {
  EXPECT_NEAR(LateralPrecision(300, Deg(0.01), 0.0, 1000), 300 * Deg(0.01), 1e-12);
  EXPECT_NEAR(LateralPrecision(300, 0.0, 1.0, 6000), 0.05, 1e-12);
  // Radial: pure depression term r^2/H * s.
  EXPECT_NEAR(RadialPrecision(300, 10, Deg(0.1), 6000, 0, 0), 9000 * Deg(0.1), 1e-9);
  EXPECT_NEAR(RadialPrecision(300, 10, 0, 6000, 0, 0.02), 0.6, 1e-12);
  EXPECT_NEAR(RadialPrecision(300, 10, 0, 6000, 0.3, 0), 9000 / 6000.0 * 0.3, 1e-12);
}

TEST(Stereo, EdgeNormalPrecision) {
  // One camera looking north; edge normal east -> lateral precision only.
  const EdgeView north{{0, 1}, 0.05, 5.0};
  EXPECT_NEAR(EdgeNormalPrecision({1, 0}, {north}), 0.05, 1e-12);
  EXPECT_NEAR(EdgeNormalPrecision({0, 1}, {north}), 5.0, 1e-12);
  // A second camera looking east carries the north-facing edge with its bearing.
  const EdgeView east{{1, 0}, 0.08, 4.0};
  EXPECT_NEAR(EdgeNormalPrecision({0, 1}, {north, east}), 1.0 / std::sqrt(1 / 25.0 + 1 / 0.0064),
              1e-12);
  EXPECT_TRUE(std::isinf(EdgeNormalPrecision({1, 0}, {})));
}

}  // namespace
}  // namespace icewatch::measure
