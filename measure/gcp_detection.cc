#include "measure/gcp_detection.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

#include <Eigen/LU>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

namespace icewatch::measure {

void GcpDetectionOptions::Check() const {
  if (!(min_side_px > 0.0)) {
    throw std::invalid_argument("GcpDetectionOptions.min_side_px: must be > 0, got " +
                                std::to_string(min_side_px));
  }
  if (refine_window_px < 1 || refine_window_px > 50) {
    throw std::invalid_argument("GcpDetectionOptions.refine_window_px: must be in [1, 50], got " +
                                std::to_string(refine_window_px));
  }
  if (max_marker_id < 1 || max_marker_id > 50) {
    throw std::invalid_argument("GcpDetectionOptions.max_marker_id: must be in [1, 50], got " +
                                std::to_string(max_marker_id));
  }
}

Eigen::Vector2d DiagonalIntersection(const std::array<Eigen::Vector2d, 4>& c) {
  // p0 + s (p2 - p0) = p1 + t (p3 - p1)
  const Eigen::Vector2d d1 = c[2] - c[0];
  const Eigen::Vector2d d2 = c[3] - c[1];
  Eigen::Matrix2d a;
  a << d1, -d2;
  const double det = a.determinant();
  if (std::abs(det) < 1e-9 * d1.squaredNorm() * d2.squaredNorm() || std::abs(det) < 1e-12) {
    return 0.25 * (c[0] + c[1] + c[2] + c[3]);
  }
  const Eigen::Vector2d st = a.inverse() * (c[1] - c[0]);
  return c[0] + st.x() * d1;
}

std::vector<GcpDetection> DetectGcpMarkers(const cv::Mat& frame,
                                           const GcpDetectionOptions& options) {
  options.Check();
  if (frame.empty()) throw std::invalid_argument("DetectGcpMarkers: empty frame");
  cv::Mat gray;
  if (frame.channels() == 3) {
    cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
  } else if (frame.channels() == 1) {
    gray = frame;
  } else {
    throw std::invalid_argument("DetectGcpMarkers: frame must have 1 or 3 channels, got " +
                                std::to_string(frame.channels()));
  }
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  // Small far markers: allow short perimeters relative to the 1080p frame.
  params->minMarkerPerimeterRate = 0.01;
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;  // refined below
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray, dict, corners, ids, params);

  std::map<int, GcpDetection> best;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < 0 || ids[i] >= options.max_marker_id || corners[i].size() != 4) continue;
    std::vector<cv::Point2f> pts = corners[i];
    double side = 0.0;
    for (int k = 0; k < 4; ++k) side += cv::norm(pts[k] - pts[(k + 1) % 4]);
    side /= 4.0;
    if (side < options.min_side_px) continue;
    // The refinement window must stay inside the black border (one sixth of the side).
    const int win = std::clamp(static_cast<int>(side / 6.0 * 0.8), 1, options.refine_window_px);
    cv::cornerSubPix(gray, pts, cv::Size(win, win), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 0.01));
    GcpDetection det;
    det.marker_id = ids[i];
    for (int k = 0; k < 4; ++k) det.corners_px[k] = Eigen::Vector2d(pts[k].x, pts[k].y);
    det.center_px = DiagonalIntersection(det.corners_px);
    det.side_px = side;
    auto it = best.find(det.marker_id);
    if (it == best.end() || it->second.side_px < det.side_px) best[det.marker_id] = det;
  }
  std::vector<GcpDetection> out;
  out.reserve(best.size());
  for (auto& [id, det] : best) out.push_back(det);
  return out;
}

}  // namespace icewatch::measure
