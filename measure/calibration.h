// Per-camera calibration from ground control points (DESIGN.md section 3): pan-zero azimuth,
// tilt offset, roll, principal offset and focal scale (one per observed zoom) by
// Levenberg-Marquardt on the reprojection error of RTK-surveyed GCPs seen at known (reported)
// PTZ positions. Standard errors come from the normal matrix scaled by the a-posteriori variance.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "measure/camera_model.h"
#include "measure/ptz_pose.h"

namespace icewatch::measure {

// One GCP seen in one frame: its surveyed ENU, where it appears in the (distorted) image, and the
// PTZ position the camera reported for that frame.
struct GcpObservation {
  std::string gcp_id;
  Eigen::Vector3d gcp_in_enu = Eigen::Vector3d::Zero();
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
  double zoom = 0.0;
  // Observations with the same frame index >= 0 were seen in one frame, so they share that
  // frame's pointing error; -1: a frame of its own.
  int frame = -1;
};

struct CalibrationOptions {
  int max_iterations = 100;
  bool solve_roll = true;
  bool solve_principal = true;
  bool solve_focal = true;
  // Observations whose zooms differ by less than this share one focal scale.
  double zoom_group_tolerance = 0.02;
  // Expected pixel noise of one observation (detection plus the head's pointing noise); only
  // the relative weight against the priors depends on it.
  double pixel_sigma_px = 2.0;
  // > 0: every frame's pointing error (pan, tilt) is a parameter with this prior sigma, and
  // pixel_sigma_px is the detection noise alone. Then the markers seen together in one frame
  // measure the intrinsics free of the head's per-move error (one marker per frame only adds its
  // pointing); 0: the pointing error is left in pixel_sigma_px.
  double frame_pointing_sigma_deg = 0.0;
  // Weak priors: for a camera that only rotates, the principal offset is nearly the same as a
  // pan/tilt offset, and the focal scale of a zoom seen by few observations is weak.
  double principal_prior_sigma_px = 20.0;
  double focal_prior_sigma = 0.05;
  // Start values; the pan-zero azimuth and tilt offset are also estimated from the data when
  // initial_from_data is set (a user rarely knows the pan-zero azimuth).
  MountOffsets initial_mount;
  bool initial_from_data = true;
  void Check() const;  // throws std::invalid_argument naming the field
};

struct CalibrationResidual {
  std::string gcp_id;
  Eigen::Vector2d residual_px = Eigen::Vector2d::Zero();  // observed - predicted
  double residual_px_norm = 0.0;
  double residual_m = 0.0;  // the pixel residual as a lateral distance at the GCP's range
  double range_m = 0.0;
  double zoom = 0.0;
};

struct CameraCalibration {
  MountOffsets mount;
  Eigen::Vector2d principal_offset_px = Eigen::Vector2d::Zero();
  Curve focal_scale_by_zoom;  // [[zoom, focal_scale], ...]; one point if one zoom was observed
  // Parameter table (angles in degrees): names, values and 1-sigma standard errors.
  std::vector<std::string> parameter_names;
  std::vector<double> values;
  std::vector<double> std_errors;
  std::vector<CalibrationResidual> residuals;
  double rms_px = 0.0;
  double rms_m = 0.0;
  double sigma0 = 0.0;  // a-posteriori unit weight (1 when pixel_sigma_px was right)
  int iterations = 0;
  bool converged = false;

  // The lens calibration at a zoom (focal scale interpolated, clamped outside the observed range).
  LensCalibration LensAt(double zoom) const;
  double StdError(const std::string& name) const;  // NaN if not solved
};

// Needs at least 3 observations (and at least as many residuals as parameters); throws
// std::invalid_argument naming the problem otherwise.
CameraCalibration CalibrateCamera(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                                  const std::vector<GcpObservation>& observations,
                                  const CalibrationOptions& options = {});

// The pixel where a camera with this calibration sees point_in_enu at a reported pose.
Projection PredictPixel(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                        const CameraCalibration& calibration, double pan_deg, double tilt_deg,
                        double zoom, const Eigen::Vector3d& point_in_enu);

// The camera view for a reported pose.
CameraView ViewFromCalibration(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                               const CameraCalibration& calibration, double pan_deg,
                               double tilt_deg, double zoom);

// JSON round trip of the calibration file the daemon loads ("icewatch-calibration/1": one entry
// per camera). FromJson throws std::invalid_argument naming the JSON path of a bad field.
nlohmann::json CalibrationToJson(const CameraCalibration& calibration);
CameraCalibration CalibrationFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace icewatch::measure
