#include "measure/ice_edge.h"

#include <gtest/gtest.h>

#include <cmath>

#include "measure/segmentation.h"

namespace icewatch::measure {
namespace {

// A vertical ice/water step at sub-pixel column x0 (area-weighted grey), ice on the left.
void StepScene(double x0, cv::Mat1b& gray, cv::Mat1b& mask) {
  gray.create(120, 200);
  mask.create(120, 200);
  for (int r = 0; r < gray.rows; ++r) {
    for (int c = 0; c < gray.cols; ++c) {
      const double ice_share = std::clamp(x0 - (c - 0.5), 0.0, 1.0);
      gray(r, c) = cv::saturate_cast<uchar>(60 + 120 * ice_share);
      mask(r, c) = c < x0 ? kSegIce : kSegWater;
    }
  }
  // The ROI stops 10 px from the top and bottom: those borders are not ice edges.
  mask.rowRange(0, 10).setTo(kSegOutside);
  mask.rowRange(110, 120).setTo(kSegOutside);
}

TEST(IceEdge, SubPixelStraightEdge) {
  for (double x0 : {100.0, 100.3, 100.7}) {
    cv::Mat1b gray, mask;
    StepScene(x0, gray, mask);
    IceEdgeOptions o;
    o.move_to_gradient = true;
    const auto edges = ExtractIceEdge(mask, gray, o);
    ASSERT_EQ(edges.size(), 1u) << x0;
    const auto& pl = edges[0];
    ASSERT_GE(pl.points.size(), 2u);
    ASSERT_EQ(pl.points.size(), pl.confidence.size());
    for (size_t i = 0; i < pl.points.size(); ++i) {
      // Pixel c covers [c - 0.5, c + 0.5]: the grey step is at x0 (the mask's at floor+0.5).
      EXPECT_NEAR(pl.points[i].x, x0, 0.25) << "x0 " << x0 << " point " << i;
      EXPECT_GT(pl.points[i].y, 8.0);
      EXPECT_LT(pl.points[i].y, 112.0);
      EXPECT_GT(pl.confidence[i], 0.5);
    }
    // Simplified: a straight edge needs few points, and they span the ROI's rows.
    EXPECT_LE(pl.points.size(), 6u);
    EXPECT_GT(std::abs(pl.points.front().y - pl.points.back().y), 80.0);
  }
}

TEST(IceEdge, MaskOnlyEdgeIsBetweenPixels) {
  cv::Mat1b gray, mask;
  StepScene(100.3, gray, mask);  // mask: ice up to column 100, so its edge is at 100.5
  const auto edges = ExtractIceEdge(mask, gray);
  ASSERT_EQ(edges.size(), 1u);
  for (const auto& p : edges[0].points) EXPECT_NEAR(p.x, 100.5, 0.1);
}

TEST(IceEdge, LowContrastLowersConfidence) {
  cv::Mat1b gray, mask;
  StepScene(100.0, gray, mask);
  const auto strong = ExtractIceEdge(mask, gray);
  cv::Mat1b flat(gray.size(), static_cast<uchar>(120));
  const auto weak = ExtractIceEdge(mask, flat);
  ASSERT_EQ(strong.size(), 1u);
  ASSERT_EQ(weak.size(), 1u);
  EXPECT_GT(strong[0].confidence[0], 0.8);
  EXPECT_LT(weak[0].confidence[0], 0.2);
}

TEST(IceEdge, NoWaterNoEdge) {
  cv::Mat1b mask(50, 50, static_cast<uchar>(kSegIce));
  mask.colRange(0, 10).setTo(kSegOutside);
  EXPECT_TRUE(ExtractIceEdge(mask, cv::Mat()).empty());
}

TEST(IceEdge, DistanceToReferenceMask) {
  cv::Mat1b gray, mask;
  StepScene(100.0, gray, mask);
  IceEdgeOptions o;
  o.move_to_gradient = true;
  const auto edges = ExtractIceEdge(mask, gray, o);
  cv::Mat1b ref(mask.size(), static_cast<uchar>(2));
  ref.colRange(0, 100).setTo(3);  // truth codes: 3 ice, 2 water
  // The edge found is at x = 100.0 (the grey step); the reference boundaries at 99.5 and 103.5.
  for (double d : EdgeDistancesToMask(edges, ref, 3, 2)) EXPECT_NEAR(d, 0.5, 0.2);
  cv::Mat1b shifted(mask.size(), static_cast<uchar>(2));
  shifted.colRange(0, 104).setTo(3);
  for (double d : EdgeDistancesToMask(edges, shifted, 3, 2)) EXPECT_NEAR(d, 3.5, 0.2);
}

}  // namespace
}  // namespace icewatch::measure
