// Per-camera calibration from ground control points (DESIGN.md section 3): pan-zero azimuth,
// tilt offset, roll, principal offset, focal scale (one per observed zoom) and the lens's radial
// distortion k1 (an offset to the datasheet curve, with a prior) by Levenberg-Marquardt on the
// reprojection error of RTK-surveyed GCPs seen at known (reported) PTZ positions; the GCP
// positions are parameters too, with the survey's accuracy as prior. Standard errors come from
// the inverse normal matrix of the full problem (priors included) scaled by the a-posteriori
// variance, so that they hold the datasheet's and the survey's uncertainty, not only the noise.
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
  // Prior sigma of the lens's k1 about its datasheet curve (unitless, the coefficient of r^2 on
  // normalised coordinates), range [0, 0.5]; > 0: one offset k1_offset added to the datasheet
  // k1 at every zoom is solved; 0: the datasheet k1 is fixed (the behaviour before finding 32).
  // 0.02: the unit-to-unit spread of a PTZ zoom lens's distortion, ~7 % of the wide end's
  // -0.28 (datasheets give the curve, not its tolerance; issue 19 models a real lens 0.02 off).
  // k1 moves a pixel by k1 r^3, so it is measured by off-centre markers at wide zooms only; at
  // long focal lengths it trades with the focal scale, which the prior then keeps honest.
  double k1_prior_sigma = 0.02;
  // The solved k1_offset is kept only when the frames determine it: its standard error (before
  // the a-posteriori sigma0 scaling) at most this share of k1_prior_sigma (range (0, 1]; 0.5:
  // the data carry at least 3x the prior's weight). Else the camera is solved again with the datasheet k1 (k1_offset 0, k1_status says
  // why): an offset the prior and the focal scale settle between them is extrapolated to wide
  // zooms, where k1 r^3 is 10-30x larger than at the fine passes' zoom (finding 36).
  double k1_max_se_share = 0.5;
  // Prior sigma (metres, per axis, range [0, 1]) of each GCP's surveyed position: the positions
  // are parameters (corrections to gcp_in_enu, one per gcp_id) with these priors. 0 on both:
  // the positions are fixed (the behaviour before finding 32); 0 on one: that axis is fixed.
  // Defaults: an RTK fix of the board centre, receiver ~1 cm + 1 ppm horizontal and ~1.5 cm
  // + 1 ppm vertical plus pole centring: 1.5 cm per horizontal axis (2 cm horizontal RMS) and
  // 2 cm vertical.
  double gcp_horizontal_sigma_m = 0.015;
  double gcp_vertical_sigma_m = 0.02;
  // > 0: the true zoom of the frames that report one zoom value is that value plus an unknown
  // (a parameter per distinct reported zoom with this prior sigma, normalised zoom units, range
  // [0, 0.05]); 0: the reported zoom is exact (the behaviour before finding 32). A head reports
  // its zoom to a step (ONVIF normalised zoom to ~0.001, ISAPI in 0.1x): the true zoom is
  // anywhere in that step, sigma = step / sqrt(12), 0.0003 for a 0.001 step. On a zoom curve
  // rising 76 mm per unit at 16 mm that is 0.14 % of the focal length per zoom setting, several
  // times the focal scale's standard error from the pair frames (finding 32).
  double zoom_report_sigma = 0.0003;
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

// A GCP's solved correction to its surveyed position (east, north, up; metres).
struct GcpCorrection {
  std::string gcp_id;
  Eigen::Vector3d correction_enu_m = Eigen::Vector3d::Zero();  // solved - surveyed
  Eigen::Vector3d std_error_m = Eigen::Vector3d::Zero();        // 0 on a fixed axis
};

struct CameraCalibration {
  MountOffsets mount;
  Eigen::Vector2d principal_offset_px = Eigen::Vector2d::Zero();
  Curve focal_scale_by_zoom;  // [[zoom, focal_scale], ...]; one point if one zoom was observed
  // Added to the datasheet k1 at every zoom (ViewFromCalibration applies it); 0 if not solved.
  double k1_offset = 0.0;
  // "solved", "datasheet: not solved" (k1_prior_sigma 0) or "datasheet: not determined by the
  // frames (standard error S of prior P)".
  std::string k1_status = "datasheet: not solved";
  // Solved GCP positions (empty if fixed); the residuals are against these.
  std::vector<GcpCorrection> gcp_corrections;
  // Parameter table (angles in degrees): names, values and 1-sigma standard errors from the
  // covariance of the full problem (the per-frame pointing and GCP positions marginalised).
  // Names: pan_zero_azimuth_deg, tilt_offset_deg, roll_deg, principal_offset_x_px,
  // principal_offset_y_px, focal_scale@zoom=Z (one per group), k1_offset.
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

// The camera view for a reported pose (the datasheet k1 plus calibration.k1_offset).
CameraView ViewFromCalibration(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                               const CameraCalibration& calibration, double pan_deg,
                               double tilt_deg, double zoom);

// JSON round trip of the calibration file the daemon loads ("icewatch-calibration/1": one entry
// per camera). FromJson throws std::invalid_argument naming the JSON path of a bad field.
// "k1_offset" is optional (files written before it read as 0); "gcp_corrections" is a report
// (written, not read back).
nlohmann::json CalibrationToJson(const CameraCalibration& calibration);
CameraCalibration CalibrationFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace icewatch::measure
