#include "measure/marker_anchor.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "measure/gcp_detection.h"

namespace icewatch::measure {

namespace {

struct Sighting {
  const SurveyedMarker* marker;
  Eigen::Vector2d pixel;
};

ViewAngles Shifted(const ViewAngles& a, const Eigen::Vector2d& delta_rad) {
  ViewAngles out = a;
  out.azimuth_rad += delta_rad.x();
  out.depression_rad += delta_rad.y();
  return out;
}

void Require(bool ok, const char* field, double value, const char* what) {
  if (!ok) {
    throw std::invalid_argument(std::string("MarkerAnchorOptions.") + field + " = " +
                                std::to_string(value) + ": " + what);
  }
}

}  // namespace

void MarkerAnchorOptions::Check() const {
  Require(min_side_px >= 4.0, "min_side_px", min_side_px, "must be >= 4");
  Require(search_deg > 0.0, "search_deg", search_deg, "must be > 0");
  Require(min_window_px >= 16, "min_window_px", min_window_px, "must be >= 16");
  Require(max_correction_deg > 0.0, "max_correction_deg", max_correction_deg, "must be > 0");
  Require(max_rms_px > 0.0, "max_rms_px", max_rms_px, "must be > 0");
  Require(pixel_sigma_px > 0.0, "pixel_sigma_px", pixel_sigma_px, "must be > 0");
}

MarkerAnchorResult AnchorViewToMarkers(const cv::Mat& image, const CameraView& view,
                                       const std::vector<SurveyedMarker>& markers,
                                       const MarkerAnchorOptions& options) {
  options.Check();
  if (image.empty()) throw std::invalid_argument("AnchorViewToMarkers: empty image");
  MarkerAnchorResult res;
  res.angles = view.angles;
  const Intrinsics& k = view.intrinsics;
  const int half = std::max(options.min_window_px,
                            static_cast<int>(std::ceil(DegToRad(options.search_deg) * k.fx)));
  GcpDetectionOptions detection;
  detection.min_side_px = options.min_side_px;
  std::vector<Sighting> seen;
  int predicted = 0;
  for (const SurveyedMarker& m : markers) {
    const Projection pr = PixelFromEnuPoint(view, m.center_in_enu);
    if (pr.status == ProjectStatus::kBehindCamera || !k.Contains(pr.pixel, -half)) continue;
    ++predicted;
    const cv::Rect window =
        cv::Rect(static_cast<int>(std::lround(pr.pixel.x())) - half,
                 static_cast<int>(std::lround(pr.pixel.y())) - half, 2 * half + 1, 2 * half + 1) &
        cv::Rect(0, 0, image.cols, image.rows);
    if (window.width < 4 * options.min_side_px || window.height < 4 * options.min_side_px) {
      continue;
    }
    for (const GcpDetection& d : DetectGcpMarkers(image(window), detection)) {
      if (d.marker_id != m.marker_id) continue;
      seen.push_back({&m, d.center_px + Eigen::Vector2d(window.x, window.y)});
      res.gcp_ids.push_back(m.gcp_id);
    }
  }
  if (seen.empty()) {
    res.reason = predicted == 0
                     ? "no surveyed marker in view"
                     : "none of the " + std::to_string(predicted) + " markers in view was found";
    return res;
  }
  // Gauss-Newton on (azimuth, depression): a pixel or two from the start, a few steps converge.
  const Eigen::Index n = static_cast<Eigen::Index>(seen.size());
  auto residuals = [&](const Eigen::Vector2d& delta, Eigen::VectorXd* r) {
    CameraView v = view;
    v.angles = Shifted(view.angles, delta);
    r->resize(2 * n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Projection pr =
          PixelFromEnuPoint(v, seen[static_cast<std::size_t>(i)].marker->center_in_enu);
      if (pr.status == ProjectStatus::kBehindCamera) return false;
      r->segment<2>(2 * i) = seen[static_cast<std::size_t>(i)].pixel - pr.pixel;
    }
    return true;
  };
  Eigen::Vector2d delta = Eigen::Vector2d::Zero();
  Eigen::MatrixXd jac(2 * n, 2);
  Eigen::VectorXd r, rp, rm;
  for (int it = 0; it < 6; ++it) {
    if (!residuals(delta, &r)) {
      res.reason = "a marker projects behind the camera";
      return res;
    }
    const double h = 1e-6;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d dp = delta, dm = delta;
      dp[c] += h;
      dm[c] -= h;
      residuals(dp, &rp);
      residuals(dm, &rm);
      jac.col(c) = -(rp - rm) / (2.0 * h);  // d(predicted)/d(delta)
    }
    const Eigen::Vector2d step = (jac.transpose() * jac).ldlt().solve(jac.transpose() * r);
    delta += step;
    if (step.norm() < 1e-9) break;
  }
  residuals(delta, &r);
  res.rms_px = std::sqrt(r.squaredNorm() / static_cast<double>(n));
  res.correction_deg = Eigen::Vector2d(RadToDeg(delta.x()), RadToDeg(delta.y()));
  const Eigen::Matrix2d cov = (jac.transpose() * jac).inverse();
  res.sigma_deg = Eigen::Vector2d(RadToDeg(std::sqrt(cov(0, 0))), RadToDeg(std::sqrt(cov(1, 1)))) *
                  options.pixel_sigma_px;
  if (res.correction_deg.cwiseAbs().maxCoeff() > options.max_correction_deg) {
    res.reason = "implausible correction " +
                 std::to_string(res.correction_deg.cwiseAbs().maxCoeff()) +
                 " deg > max_correction_deg " + std::to_string(options.max_correction_deg);
    return res;
  }
  if (n > 1 && res.rms_px > options.max_rms_px) {
    res.reason = "markers disagree: rms " + std::to_string(res.rms_px) + " px > max_rms_px " +
                 std::to_string(options.max_rms_px);
    return res;
  }
  res.angles = Shifted(view.angles, delta);
  res.accepted = true;
  res.reason = "ok";
  return res;
}

}  // namespace icewatch::measure
