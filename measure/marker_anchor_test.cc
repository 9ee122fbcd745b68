#include "measure/marker_anchor.h"

#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "measure/camera_model.h"

namespace icewatch::measure {
namespace {

CameraView TestView() {
  LensDatasheet lens;
  lens.zoom_curve_mm = {{0.0, 4.8}, {0.25, 21.0}, {1.0, 120.0}};
  lens.k1 = {{0.0, -0.28}, {0.25, -0.05}, {1.0, 0.0}};
  lens.k2 = {{0.0, 0.07}, {1.0, 0.0}};
  CameraView v;
  v.center_in_enu = Eigen::Vector3d(0, 0, 9.0);
  v.angles.azimuth_rad = DegToRad(10.0);
  v.angles.depression_rad = DegToRad(2.5);
  v.angles.roll_rad = DegToRad(0.05);
  v.intrinsics = IntrinsicsAtZoom(lens, LensCalibration{1.01, {3.0, -2.0}}, 0.2);
  return v;
}

// A grey frame with ArUco marker `id` (18 px, on a white border) centred at `center_px`,
// drawn at 4x and area-averaged so its centre is sub-pixel exact.
void DrawMarker(int id, const Eigen::Vector2d& center_px, cv::Mat* frame) {
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Mat marker;
  cv::aruco::drawMarker(dict, id, 120, marker, 1);
  cv::Mat panel(160, 160, CV_8U, cv::Scalar(255));
  marker.copyTo(panel(cv::Rect(20, 20, 120, 120)));
  const double s = 18.0 / 120.0 * 4.0;  // panel pixel -> 4x frame pixel
  // 4x pixel centre of frame pixel x is 4x + 1.5; the panel's centre is (79.5, 79.5).
  const cv::Matx23d a(s, 0, 4 * center_px.x() + 1.5 - s * 79.5, 0, s,
                      4 * center_px.y() + 1.5 - s * 79.5);
  cv::Mat big(frame->size() * 4, CV_8U, cv::Scalar(110));
  cv::warpAffine(panel, big, a, big.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  cv::resize(big, *frame, frame->size(), 0, 0, cv::INTER_AREA);
}

TEST(MarkerAnchorTest, OneMarkerRecoversAzimuthAndDepression) {
  const CameraView truth = TestView();
  const SurveyedMarker gcp{"gcp-3", 3, Eigen::Vector3d(60.0, 180.0, 0.6)};
  const Projection pr = PixelFromEnuPoint(truth, gcp.center_in_enu);
  ASSERT_TRUE(pr.ok());
  cv::Mat frame(truth.intrinsics.height, truth.intrinsics.width, CV_8U);
  DrawMarker(3, pr.pixel, &frame);

  CameraView start = truth;  // the head's pointing error
  start.angles.azimuth_rad += DegToRad(0.08);
  start.angles.depression_rad -= DegToRad(0.05);
  const SurveyedMarker elsewhere{"gcp-9", 9, Eigen::Vector3d(-150.0, 20.0, 0.5)};
  const MarkerAnchorResult a = AnchorViewToMarkers(frame, start, {elsewhere, gcp});
  ASSERT_TRUE(a.accepted) << a.reason;
  ASSERT_EQ(a.gcp_ids.size(), 1u);
  EXPECT_EQ(a.gcp_ids[0], "gcp-3");
  EXPECT_NEAR(a.correction_deg.x(), -0.08, 0.003);
  EXPECT_NEAR(a.correction_deg.y(), 0.05, 0.003);
  EXPECT_NEAR(RadToDeg(a.angles.azimuth_rad), 10.0, 0.003);
  EXPECT_NEAR(RadToDeg(a.angles.depression_rad), 2.5, 0.003);
  EXPECT_DOUBLE_EQ(a.angles.roll_rad, start.angles.roll_rad);  // one point cannot tell roll
  EXPECT_GT(a.sigma_deg.x(), 0.0);
}

TEST(MarkerAnchorTest, SaysWhyNotAndKeepsThePose) {
  const CameraView view = TestView();
  const SurveyedMarker gcp{"gcp-3", 3, Eigen::Vector3d(60.0, 180.0, 0.6)};
  const cv::Mat blank(view.intrinsics.height, view.intrinsics.width, CV_8U, cv::Scalar(110));
  MarkerAnchorResult a = AnchorViewToMarkers(blank, view, {gcp});
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(a.reason, "none of the 1 markers in view was found");
  EXPECT_DOUBLE_EQ(a.angles.azimuth_rad, view.angles.azimuth_rad);

  const SurveyedMarker behind{"gcp-1", 1, Eigen::Vector3d(0.0, -100.0, 0.5)};
  a = AnchorViewToMarkers(blank, view, {behind});
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(a.reason, "no surveyed marker in view");

  // A marker found far from where it should be: a wrong survey, not the pointing.
  cv::Mat frame(view.intrinsics.height, view.intrinsics.width, CV_8U);
  const Projection pr = PixelFromEnuPoint(view, gcp.center_in_enu);
  DrawMarker(3, pr.pixel + Eigen::Vector2d(30.0, 0.0), &frame);
  MarkerAnchorOptions tight;
  tight.max_correction_deg = 0.05;
  a = AnchorViewToMarkers(frame, view, {gcp}, tight);
  EXPECT_FALSE(a.accepted);
  EXPECT_NE(a.reason.find("implausible correction"), std::string::npos) << a.reason;

  MarkerAnchorOptions bad;
  bad.search_deg = 0.0;
  EXPECT_THROW(AnchorViewToMarkers(frame, view, {gcp}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace icewatch::measure
