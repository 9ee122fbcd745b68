// Segmentation and edge quality on frames of the simulator (the oracle), against its truth mask.
// Thresholds sit below what bench/segmentation_quality measured on the same views (in brackets).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "measure/ice_edge.h"
#include "measure/segmentation.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::measure {
namespace {

const std::string kScenario = std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";

struct View {
  int epoch;
  int camera;
  double east, north;  // ground point aimed at
  double zoom;
};

struct Scored {
  double iou = 0, ice_fraction = 0, truth_ice_fraction = 0, edge_median = -1;
};

class SegmentationSim : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new sim::Scenario(sim::LoadScenario(kScenario));
    renderer_ = new sim::Renderer(*scenario_);
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete scenario_;
  }

  static Scored Run(const View& v) {
    const auto& cam = scenario_->cameras.at(static_cast<size_t>(v.camera));
    const double de = v.east - cam.enu.x(), dn = v.north - cam.enu.y();
    sim::TruePointing p;
    p.azimuth_deg = std::atan2(de, dn) * 180.0 / M_PI;
    p.depression_deg =
        std::atan2(cam.enu.z() - scenario_->surface_up_m, std::hypot(de, dn)) * 180.0 / M_PI;
    p.zoom = v.zoom;
    const auto& epoch = scenario_->ice.at(static_cast<size_t>(v.epoch));
    const auto f = renderer_->Render(cam, p, epoch.from + std::chrono::hours(12));
    const cv::Mat1b truth = f.truth_mask;
    const cv::Mat1b roi = (truth == sim::kMaskWater) | (truth == sim::kMaskIce);
    const auto seg = SegmentIce(f.image, roi);
    cv::Mat gray;
    cv::cvtColor(f.image, gray, cv::COLOR_BGR2GRAY);
    auto d =
        EdgeDistancesToMask(ExtractIceEdge(seg.mask, gray), truth, sim::kMaskIce, sim::kMaskWater);
    Scored s;
    s.iou = LabelIoU(seg.mask, truth, kSegIce, sim::kMaskIce, roi);
    s.ice_fraction = seg.stats.ice_fraction;
    s.truth_ice_fraction =
        static_cast<double>(cv::countNonZero(truth == sim::kMaskIce)) / cv::countNonZero(roi);
    if (!d.empty()) {
      std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
      s.edge_median = d[d.size() / 2];
    }
    return s;
  }

  static sim::Scenario* scenario_;
  static sim::Renderer* renderer_;
};
sim::Scenario* SegmentationSim::scenario_ = nullptr;
sim::Renderer* SegmentationSim::renderer_ = nullptr;

TEST_F(SegmentationSim, OpenWaterHasNoIce) {
  const Scored s = Run({0, 0, 0.38, 4.15, 0.0});  // epoch 0: no ice yet
  EXPECT_EQ(s.truth_ice_fraction, 0.0);
  EXPECT_LT(s.ice_fraction, 0.01);
}

TEST_F(SegmentationSim, GreyShoreIceWideView) {
  const Scored s = Run({1, 0, -98.87, -64.59, 0.0});  // [IoU 0.97, edge median 1.85 px]
  EXPECT_GT(s.truth_ice_fraction, 0.1);
  EXPECT_GT(s.iou, 0.90);
  EXPECT_NEAR(s.ice_fraction, s.truth_ice_fraction, 0.03);
  EXPECT_GT(s.edge_median, 0.0);
  EXPECT_LT(s.edge_median, 3.0);
}

TEST_F(SegmentationSim, SnowIceZoomed) {
  const Scored s = Run({2, 0, -39.47, 72.69, 0.25});  // [IoU 0.998, edge median 0.95 px]
  EXPECT_GT(s.truth_ice_fraction, 0.3);
  EXPECT_GT(s.iou, 0.98);
  EXPECT_GT(s.edge_median, 0.0);
  EXPECT_LT(s.edge_median, 1.6);
}

TEST_F(SegmentationSim, GreyIceWithGlareAndLowSun) {
  const Scored s = Run({4, 1, 0.38, 4.15, 0.25});  // [IoU 0.99, edge median 0.94 px]
  EXPECT_GT(s.truth_ice_fraction, 0.02);
  EXPECT_GT(s.iou, 0.90);
  EXPECT_LT(s.edge_median, 2.0);
}

}  // namespace
}  // namespace icewatch::measure
