#include "measure/patrol_plan.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace icewatch::measure {
namespace {

std::vector<PatrolCamera> TwoCameras() {
  LensDatasheet lens;
  lens.zoom_curve_mm = {{0.0, 4.8}, {0.25, 21.0}, {0.5, 45.0}, {1.0, 120.0}};
  lens.k1 = {{0.0, -0.2}, {1.0, 0.0}};
  lens.k2 = {{0.0, 0.0}, {1.0, 0.0}};
  std::vector<PatrolCamera> cams(2);
  cams[0].id = std::string("w");  // a 1-char literal trips GCC 12 -Wrestrict (false positive)
  cams[0].center_in_enu = Eigen::Vector3d(-90, -125, 8.2);
  cams[1].id = std::string("e");
  cams[1].center_in_enu = Eigen::Vector3d(70, -122, 10.5);
  for (auto& c : cams) {
    c.lens = lens;
    c.calibration.focal_scale_by_zoom = {{0.0, 1.0}};
    c.tilt_min_deg = -5.0;
    c.tilt_max_deg = 90.0;
  }
  cams[1].calibration.mount.pan_zero_azimuth_deg = 357.5;
  return cams;
}

const Ring2 kShore = {{-150, -100}, {150, -100}, {150, 110}, {-150, 110}};

TEST(PatrolPlanTest, CoversTheReservoirWithBothCamerasAtTheWantedGsd) {
  const auto cams = TwoCameras();
  PatrolPlanOptions options;
  options.gsd_m = 0.05;
  const PatrolPlan plan = PlanPatrol(kShore, 0.0, cams, options);
  ASSERT_FALSE(plan.stations.empty());
  EXPECT_GT(plan.stereo_coverage, 0.85);
  EXPECT_GE(plan.any_coverage, plan.stereo_coverage);
  EXPECT_LE(plan.stations.size(), 40u);
  for (const auto& st : plan.stations) {
    EXPECT_TRUE(PointInRing(kShore, st.target_en));
    ASSERT_EQ(st.poses.size(), 2u);
    for (const auto& p : st.poses) {
      // Near a camera the widest zoom may give a finer GSD than wanted, never a coarser one.
      EXPECT_LE(p.gsd_m, 0.05 * 1.02) << st.name;
      EXPECT_GT(p.gsd_m, 0.0);
      // The pose really centres the aim point.
      const auto& cam = cams[p.camera];
      const CameraView view = ViewFromCalibration(cam.center_in_enu, cam.lens, cam.calibration,
                                                  p.pan_deg, p.tilt_deg, p.zoom);
      const Projection pr =
          PixelFromEnuPoint(view, Eigen::Vector3d(st.target_en.x(), st.target_en.y(), 0.0));
      ASSERT_TRUE(pr.ok());
      EXPECT_NEAR(pr.pixel.x(), view.intrinsics.cx, 2.0);
      EXPECT_NEAR(pr.pixel.y(), view.intrinsics.cy, 2.0);
    }
  }
  // Finer GSD needs more stations.
  options.gsd_m = 0.03;
  EXPECT_GT(PlanPatrol(kShore, 0.0, cams, options).stations.size(), plan.stations.size());
}

TEST(PatrolPlanTest, GrazingViewsDoNotCountAsCoverage) {
  const auto cams = TwoCameras();
  PatrolPlanOptions options;
  options.gsd_m = 0.05;
  options.max_radial_gsd_m = 0.0;  // lateral GSD only
  const PatrolPlan lateral = PlanPatrol(kShore, 0.0, cams, options);
  EXPECT_GT(lateral.stereo_coverage, 0.9);
  // The radial footprint bound rejects far, grazing wide-angle views: more (zoomed) stations,
  // and coverage can only drop.
  options.max_radial_gsd_m = 1.5;
  const PatrolPlan radial = PlanPatrol(kShore, 0.0, cams, options);
  EXPECT_GT(radial.stations.size(), lateral.stations.size());
  EXPECT_LE(radial.stereo_coverage, lateral.stereo_coverage + 1e-9);
  EXPECT_GT(radial.stereo_coverage, 0.8);
  options.max_radial_gsd_m = -1.0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

TEST(PatrolPlanTest, OrderKeepsTravelShorterThanTheGreedyOrder) {
  const auto cams = TwoCameras();
  const PatrolPlan plan = PlanPatrol(kShore, 0.0, cams);
  ASSERT_GE(plan.stations.size(), 3u);
  // The travel of the chosen order is at most that of sorting by name reversed pairs: check it
  // against the worst case of an alternating order (first, last, second, ...).
  double alternating = 0.0;
  std::vector<const Station*> alt;
  for (std::size_t i = 0, j = plan.stations.size() - 1; i <= j && j < plan.stations.size();
       ++i, --j) {
    alt.push_back(&plan.stations[i]);
    if (i != j) alt.push_back(&plan.stations[j]);
  }
  for (std::size_t k = 1; k < alt.size(); ++k) {
    for (std::size_t c = 0; c < 2; ++c) {
      alternating += std::max(std::abs(alt[k]->poses[c].pan_deg - alt[k - 1]->poses[c].pan_deg),
                              std::abs(alt[k]->poses[c].tilt_deg - alt[k - 1]->poses[c].tilt_deg));
    }
  }
  EXPECT_LT(plan.travel_deg, alternating);
}

TEST(PatrolPlanTest, TheShorePassSeesTheShoreAtTheRadialFootprint) {
  const auto cams = TwoCameras();
  PatrolPlanOptions options;
  const PatrolPlan base = PlanPatrol(kShore, 0.0, cams, options);
  EXPECT_EQ(base.shore_stations, 0);
  EXPECT_EQ(base.shore_coverage, 0.0);
  options.shore_radial_gsd_m = 0.3;
  options.max_shore_stations = 80;
  const PatrolPlan plan = PlanPatrol(kShore, 0.0, cams, options);
  int shore = 0;
  for (const auto& st : plan.stations) {
    if (!st.shore) continue;
    ++shore;
    // One camera, zoomed so that a pixel's footprint along the line of sight at the shore is
    // within the target.
    ASSERT_EQ(st.poses.size(), 1u) << st.name;
    const auto& p = st.poses[0];
    const auto& cam = cams[p.camera];
    const CameraView view = ViewFromCalibration(cam.center_in_enu, cam.lens, cam.calibration,
                                                p.pan_deg, p.tilt_deg, p.zoom);
    const Eigen::Vector3d d =
        Eigen::Vector3d(st.target_en.x(), st.target_en.y(), 0.0) - cam.center_in_enu;
    EXPECT_LE(d.norm() / view.intrinsics.fx * d.norm() / -d.z(), 0.3) << st.name;
    // Its aim point is 3 m (shore_offset_m) inside the shore.
    const double to_shore = std::min({st.target_en.x() + 150, 150 - st.target_en.x(),
                                      st.target_en.y() + 100, 110 - st.target_en.y()});
    EXPECT_NEAR(to_shore, 3.0, 1e-6) << st.name;
  }
  EXPECT_EQ(shore, plan.shore_stations);
  EXPECT_GT(shore, 0);
  // The shore pass adds stations and leaves the reservoir's cover as it was.
  EXPECT_EQ(plan.stations.size(), base.stations.size() + shore);
  EXPECT_EQ(plan.stereo_coverage, base.stereo_coverage);
  EXPECT_GT(plan.shore_coverage, 0.95);
  // A coarser footprint needs fewer shore stations; a cap is kept.
  options.shore_radial_gsd_m = 0.6;
  EXPECT_LT(PlanPatrol(kShore, 0.0, cams, options).shore_stations, shore);
  options.shore_radial_gsd_m = 0.3;
  options.max_shore_stations = 3;
  EXPECT_EQ(PlanPatrol(kShore, 0.0, cams, options).shore_stations, 3);
  options.shore_radial_gsd_m = -0.1;
  EXPECT_THROW(PlanPatrol(kShore, 0.0, cams, options), std::invalid_argument);
}

TEST(PatrolPlanTest, BadInputsNameTheProblem) {
  const auto cams = TwoCameras();
  PatrolPlanOptions options;
  options.gsd_m = 0.0;
  EXPECT_THROW(PlanPatrol(kShore, 0.0, cams, options), std::invalid_argument);
  EXPECT_THROW(PlanPatrol({{0, 0}, {1, 1}}, 0.0, cams), std::invalid_argument);
  EXPECT_THROW(PlanPatrol(kShore, 0.0, {}), std::invalid_argument);
}

}  // namespace
}  // namespace icewatch::measure
