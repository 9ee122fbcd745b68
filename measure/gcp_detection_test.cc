#include "measure/gcp_detection.h"

#include <gtest/gtest.h>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

namespace icewatch::measure {
namespace {

// A marker drawn on a white panel, warped into a grey frame by a known homography.
cv::Mat WarpedMarker(int id, const cv::Matx33d& h, cv::Size size) {
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Mat marker;
  cv::aruco::drawMarker(dict, id, 120, marker, 1);
  cv::Mat panel(160, 160, CV_8U, cv::Scalar(255));
  marker.copyTo(panel(cv::Rect(20, 20, 120, 120)));
  // Warped at 4x then area-averaged: a point-sampled warp would alias the edges.
  const cv::Matx33d up4(4, 0, 1.5, 0, 4, 1.5, 0, 0, 1);  // frame pixel -> 4x pixel centres
  cv::Mat big(size * 4, CV_8U, cv::Scalar(90));
  cv::warpPerspective(panel, big, up4 * h, big.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  cv::Mat frame;
  cv::resize(big, frame, size, 0, 0, cv::INTER_AREA);
  return frame;
}

TEST(GcpDetectionTest, FindsMarkerCentreUnderPerspectiveToSubPixel) {
  // Panel pixel (x, y) -> frame; the marker centre is panel (80, 80) (pixel centres at integers:
  // the marker spans [19.5, 139.5] in panel coordinates).
  const cv::Matx33d h(0.30, 0.02, 400.0, -0.01, 0.28, 300.0, 0.0004, 0.0, 1.0);
  const cv::Mat frame = WarpedMarker(3, h, cv::Size(800, 600));
  const auto dets = DetectGcpMarkers(frame);
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_EQ(dets[0].marker_id, 3);
  const cv::Vec3d c = h * cv::Vec3d(79.5, 79.5, 1.0);
  const Eigen::Vector2d expected(c[0] / c[2], c[1] / c[2]);
  EXPECT_LT((dets[0].center_px - expected).norm(), 0.35)
      << dets[0].center_px.transpose() << " vs " << expected.transpose();
  EXPECT_GT(dets[0].side_px, 25.0);
}

TEST(GcpDetectionTest, DropsTooSmallMarkersAndEmptyFrames) {
  const cv::Matx33d h(0.08, 0.0, 100.0, 0.0, 0.08, 100.0, 0.0, 0.0, 1.0);
  const cv::Mat frame = WarpedMarker(1, h, cv::Size(300, 300));
  GcpDetectionOptions options;
  options.min_side_px = 20.0;
  EXPECT_TRUE(DetectGcpMarkers(frame, options).empty());
  EXPECT_THROW(DetectGcpMarkers(cv::Mat()), std::invalid_argument);
  options.min_side_px = -1.0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

TEST(GcpDetectionTest, DiagonalIntersectionOfASquareIsItsCentre) {
  const std::array<Eigen::Vector2d, 4> c = {Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0),
                                            Eigen::Vector2d(4, 4), Eigen::Vector2d(0, 4)};
  EXPECT_LT((DiagonalIntersection(c) - Eigen::Vector2d(2, 2)).norm(), 1e-12);
}

}  // namespace
}  // namespace icewatch::measure
