#include "measure/mask_edge_refine.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "measure/segmentation.h"

namespace icewatch::measure {
namespace {

// Left of column edge_col: water (bluish); right: ice (neutral). A coarse mask whose boundary
// is `offset` columns off the true one (positive: too much ice).
struct Scene {
  cv::Mat3b image;
  cv::Mat1b mask;
};

Scene MakeScene(int edge_col, int offset, cv::Vec3b water, cv::Vec3b ice) {
  Scene s;
  s.image = cv::Mat3b(60, 80, water);
  s.image(cv::Rect(edge_col, 0, 80 - edge_col, 60)).setTo(ice);
  s.mask = cv::Mat1b(60, 80, static_cast<unsigned char>(kSegWater));
  s.mask(cv::Rect(edge_col - offset, 0, 80 - edge_col + offset, 60)).setTo(kSegIce);
  return s;
}

int FirstIceColumn(const cv::Mat1b& mask, int row) {
  for (int c = 0; c < mask.cols; ++c) {
    if (mask(row, c) == kSegIce) return c;
  }
  return -1;
}

TEST(MaskEdgeRefine, MovesAnOffsetBoundaryOntoTheColourStep) {
  for (int offset : {-2, -1, 1, 2}) {
    // Bright grazing water beside darker grey ice: brightness alone would invert the decision.
    const Scene s = MakeScene(40, offset, cv::Vec3b(190, 160, 130), cv::Vec3b(120, 120, 116));
    MaskEdgeRefineStats stats;
    const cv::Mat1b out = RefineMaskEdge(s.image, s.mask, {}, &stats);
    for (int r = 5; r < 55; r += 10) EXPECT_EQ(FirstIceColumn(out, r), 40) << "offset " << offset;
    EXPECT_EQ(stats.to_ice + stats.to_water, 60L * std::abs(offset)) << "offset " << offset;
  }
}

TEST(MaskEdgeRefine, KeepsTheLabelsWithoutColourContrast) {
  // Fog: both sides neutral; the refinement has nothing to snap to.
  const Scene s = MakeScene(40, 2, cv::Vec3b(150, 150, 150), cv::Vec3b(200, 200, 200));
  const cv::Mat1b out = RefineMaskEdge(s.image, s.mask);
  EXPECT_EQ(cv::countNonZero(out != s.mask), 0);
}

TEST(MaskEdgeRefine, NeverTouchesPixelsOutsideTheRoi) {
  Scene s = MakeScene(40, 2, cv::Vec3b(190, 160, 130), cv::Vec3b(120, 120, 116));
  s.mask(cv::Rect(0, 0, 80, 10)).setTo(kSegOutside);
  const cv::Mat1b out = RefineMaskEdge(s.image, s.mask);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(0, 0, 80, 10)) != kSegOutside), 0);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(0, 10, 80, 50)) == kSegOutside), 0);
  EXPECT_EQ(FirstIceColumn(out, 30), 40);
}

TEST(MaskEdgeRefine, OneClassMaskIsUnchanged) {
  const Scene s = MakeScene(40, 0, cv::Vec3b(190, 160, 130), cv::Vec3b(120, 120, 116));
  const cv::Mat1b all_water(s.mask.size(), static_cast<unsigned char>(kSegWater));
  EXPECT_EQ(cv::countNonZero(RefineMaskEdge(s.image, all_water) != all_water), 0);
}

TEST(MaskEdgeRefine, RejectsBadOptionsAndInputs) {
  const Scene s = MakeScene(40, 0, cv::Vec3b(190, 160, 130), cv::Vec3b(120, 120, 116));
  MaskEdgeRefineOptions o;
  o.ice_share = 1.5;
  EXPECT_THROW(RefineMaskEdge(s.image, s.mask, o), std::invalid_argument);
  cv::Mat gray;
  cv::cvtColor(s.image, gray, cv::COLOR_BGR2GRAY);
  EXPECT_THROW(RefineMaskEdge(gray, s.mask), std::invalid_argument);
}

}  // namespace
}  // namespace icewatch::measure
