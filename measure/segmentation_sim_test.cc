// Segmentation and edge quality on frames of the simulator (the oracle), against its truth mask.
// Thresholds sit below what bench/segmentation_quality measured on the same views (in brackets).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>

#include "measure/ice_edge.h"
#include "measure/mask_edge_refine.h"
#include "measure/segmentation.h"
#include "measure/station_pipeline.h"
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

// Mean signed offset (px) of the mask's ice edge from the truth's along image columns, where
// a column crosses the true edge once within +-10 rows: + = the ice comes out short.
double SignedColumnOffset(const cv::Mat1b& mask, const cv::Mat1b& truth) {
  double sum = 0.0;
  long n = 0;
  for (int c = 0; c < truth.cols; ++c) {
    for (int r = 11; r + 11 < truth.rows; ++r) {
      const unsigned char t0 = truth(r - 1, c), t1 = truth(r, c);
      const bool crossing = (t0 == sim::kMaskWater && t1 == sim::kMaskIce) ||
                            (t0 == sim::kMaskIce && t1 == sim::kMaskWater);
      if (!crossing) continue;
      bool clean = true;
      for (int k = r - 10; k < r + 10 && clean; ++k) {
        clean = (k == r - 1 || truth(k, c) == truth(k + 1, c)) && mask(k, c) != kSegOutside;
      }
      if (!clean) continue;
      int best = 99;
      for (int k = r - 10; k < r + 10; ++k) {
        if (mask(k, c) != mask(k + 1, c) && std::abs(k + 1 - r) < std::abs(best)) best = k + 1 - r;
      }
      if (best == 99) continue;
      sum += t1 == sim::kMaskIce ? best : -best;
      ++n;
    }
  }
  return n > 0 ? sum / static_cast<double>(n) : NAN;
}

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

  // The view aimed at its ground point, rendered at noon of its epoch.
  static sim::RenderedFrame RenderView(const View& v) {
    const auto& cam = scenario_->cameras.at(static_cast<size_t>(v.camera));
    const double de = v.east - cam.enu.x(), dn = v.north - cam.enu.y();
    sim::TruePointing p;
    p.azimuth_deg = std::atan2(de, dn) * 180.0 / M_PI;
    p.depression_deg =
        std::atan2(cam.enu.z() - scenario_->surface_up_m, std::hypot(de, dn)) * 180.0 / M_PI;
    p.zoom = v.zoom;
    const auto& epoch = scenario_->ice.at(static_cast<size_t>(v.epoch));
    return renderer_->Render(cam, p, epoch.from + std::chrono::hours(12));
  }

  static Scored Run(const View& v) {
    const auto f = RenderView(v);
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

  // The pipeline's segmentation then its mask-edge refinement, with the pipeline's options.
  static double RefinedEdgeOffset(const View& v) {
    const auto f = RenderView(v);
    const cv::Mat1b truth = f.truth_mask;
    const cv::Mat1b roi = (truth == sim::kMaskWater) | (truth == sim::kMaskIce);
    const StationPipelineOptions pipeline;
    const auto seg = SegmentIce(f.image, roi, pipeline.segmentation);
    return SignedColumnOffset(RefineMaskEdge(f.image, seg.mask, pipeline.mask_edge), truth);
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

TEST_F(SegmentationSim, RefinedEdgeLiesWithinAPixelOfTheTruthInEveryCondition) {
  // Fog (the lead from both cameras, the south-east water), grey ice, glare and snow. Measured
  // (signed, + = ice short): +0.83, -0.63, +0.42, +0.06, +0.06, -0.41, -0.63, +0.08 px, mean
  // -0.03; the per-view spread is what the clustering, JPEG's half-resolution colour and the
  // slush margin leave (bench/ACCURACY_NOTES.md finding 19).
  double sum = 0.0;
  int n = 0;
  for (const View& v :
       {View{3, 1, -45, 48, 0.17}, View{3, 1, 110, -75, 0.1}, View{3, 0, -45, 30, 0.12},
        View{1, 0, -120, 40, 0.15}, View{1, 1, -100, 60, 0.15}, View{4, 1, 0.38, 4.15, 0.25},
        View{2, 0, -39.47, 72.69, 0.25}, View{4, 0, 20, -30, 0.2}}) {
    const double offset = RefinedEdgeOffset(v);
    std::printf("epoch %d camera %d aim (%g, %g) zoom %g: signed edge offset %+.3f px\n", v.epoch,
                v.camera, v.east, v.north, v.zoom, offset);
    EXPECT_LT(std::abs(offset), 1.0) << "epoch " << v.epoch << " aim " << v.east << "," << v.north;
    sum += offset;
    ++n;
  }
  EXPECT_LT(std::abs(sum / n), 0.2);
}

}  // namespace
}  // namespace icewatch::measure
