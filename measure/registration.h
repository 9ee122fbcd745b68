// Pose refinement by image registration (DESIGN.md section 3, "Consequence"): a new frame of a
// patrol station is registered to that station's reference keyframe on static land regions, and
// the image motion becomes corrections of pan, tilt and roll.
//
// Image motion: direct (ECC-like: intensities, gain/bias-invariant correlation) Euclidean alignment
// coarse to fine on an image pyramid, by inverse-compositional Gauss-Newton on the land pixels
// with the strongest gradients (measure/direct_alignment.h), ORB features + RANSAC as the
// fallback when it fails. Motion to pose: the warp is turned into
// pairs of camera rays (keyframe pixel -> frame pixel), the relative rotation is solved exactly
// (Kabsch), and the new camera rotation is decomposed into azimuth, depression and roll with the
// DESIGN.md section 2 convention (azimuth about up, depression about the camera's right axis,
// roll about the optical axis). No small-angle pan ~ dx / fx / cos(depression) shortcut.
#pragma once

#include <Eigen/Core>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace icewatch::measure {

struct RegistrationOptions {
  int pyramid_levels = 3;  // ECC levels below full resolution (each halves the size)
  // Finest level ECC runs at: 0 full resolution, 1 half (4x cheaper, but on simulated shore
  // strips with little vertical structure it settled 0.08 deg off in tilt; full resolution did
  // not).
  int finest_level = 0;
  int max_iterations = 60;          // ECC iterations per level
  double eps = 1e-6;                // unused since the direct aligner (kept for source compat.)
  double eps_px = 1e-3;             // convergence: largest pixel motion of an update
  int max_points = 60000;           // land pixels used per level (strongest gradients first)
  double min_correlation = 0.80;    // ECC correlation below this: rejected (or fallback)
  double max_correction_deg = 1.5;  // larger pan/tilt/roll corrections are implausible
  // A pan/tilt head does not turn about its optical axis between moves: the content of a frame
  // re-taken at a station rotates by about dpan sin(depression), hundredths of a degree. More is a
  // false match (in fog, locally normalised fits turn the image by a tenth of a degree and move
  // the bearing the wrong way; bench/ACCURACY_NOTES.md finding 13). Degrees, > 0.
  double max_image_rotation_deg = 0.06;
  double min_mask_fraction = 0.01;  // land mask must cover at least this share of the frame
  // When the direct alignment fails, retry it on locally contrast-normalised images (each pixel
  // minus its Gaussian local mean, over the local standard deviation): fog blends the land with
  // the air light by distance, a gain and bias that vary across the frame, which the global
  // gain/bias invariance of the correlation does not absorb (fogged frames correlate at 0.3-0.7
  // or negatively with clear-weather keyframes; bench/ACCURACY_NOTES.md finding 13).
  bool contrast_normalized_retry = true;
  // Gaussian sigma of the local mean and deviation. 2027-01-10, frames refined of 34 (fog RMSE):
  // 6 without the retry (0.687 m), sigma 4: 8, 12: 10 (0.660), 30: 13 (0.594), 60: 16 (0.643).
  double contrast_sigma_px = 30.0;
  // When the direct alignment from no motion fails, retry it from the translation that phase
  // correlation of the masked land finds (before the normalised retry). The alignment only
  // reaches a few pixels at its coarsest level, i.e. tens of pixels at full resolution, and less
  // on streaked land (fields seen at a grazing angle); a zoomed view's per-move pointing error
  // can exceed that (0.1 deg is 35 px at fy 20,000), while phase correlation weighs every shift
  // of the crop at once.
  bool translation_search_retry = true;
  bool feature_fallback = true;     // ORB + RANSAC when ECC fails
  int min_inliers = 25;             // fallback: fewer RANSAC inliers is a rejection
  void Check() const;               // throws std::invalid_argument naming the field
};

// Pinhole intrinsics of the frame (undistorted coordinates; keep corrections near the centre).
struct PinholeIntrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
};

// Camera pointing, degrees: azimuth (clockwise from north), depression (down positive), roll.
struct Pointing {
  double azimuth_deg = 0.0;
  double depression_deg = 0.0;
  double roll_deg = 0.0;
};

struct ImageMotion {
  bool ok = false;
  cv::Matx23d keyframe_to_frame = cv::Matx23d(1, 0, 0, 0, 1, 0);  // frame pixel = W * key pixel
  double dx_px = 0.0, dy_px = 0.0;  // motion of the principal point (frame - keyframe)
  double rotation_deg = 0.0;        // in-image rotation of the content (+u towards +v > 0)
  double correlation = 0.0;         // ECC correlation (or inlier ratio for features)
  int inliers = 0;                  // features only
  std::string method;               // "ecc", "ecc-searched", "ecc-normalized" or "orb"
  std::string failure;              // why not ok
};

struct PoseCorrection {
  bool accepted = false;
  std::string reason;      // rejection reason, or "ok"
  double dpan_deg = 0.0;   // add to the reported pan (= azimuth change)
  double dtilt_deg = 0.0;  // add to the reported tilt (= depression change)
  double droll_deg = 0.0;
  Pointing refined;      // the frame's pointing after the correction
  double quality = 0.0;  // 0..1
  ImageMotion motion;
};

// World-from-camera rotation (ENU from OpenCV camera axes) for a pointing, and back.
Eigen::Matrix3d EnuFromCamera(const Pointing& p);
Pointing PointingFromRotation(const Eigen::Matrix3d& enu_from_cam);

// Estimates the motion of `frame` relative to `keyframe` (both CV_8U grey, same size) on the
// pixels where land_mask (keyframe coordinates, CV_8U, nonzero = static land) is set.
ImageMotion EstimateImageMotion(const cv::Mat& keyframe, const cv::Mat& frame,
                                const cv::Mat& land_mask, const PinholeIntrinsics& k,
                                const RegistrationOptions& options = {});

// The frame's pointing from the keyframe's (known) pointing and the image motion.
// frame_reported: what the head reports for the new frame (the correction is relative to it).
PoseCorrection MotionToPoseCorrection(const ImageMotion& motion, const PinholeIntrinsics& k,
                                      const Pointing& keyframe_pointing,
                                      const Pointing& frame_reported,
                                      const RegistrationOptions& options = {});

// Reference keyframes per (station, camera): set once (calibration or the first good patrol),
// then every new frame is refined against it.
class KeyframeStore {
 public:
  struct Keyframe {
    cv::Mat gray;       // CV_8U
    cv::Mat land_mask;  // CV_8U
    Pointing pointing;  // its (refined) pointing
    PinholeIntrinsics intrinsics;
    // > 0: the pointing is absolute (fitted to the surveyed shoreline), with this depression
    // sigma; 0: relative to the reported captures only.
    double absolute_depression_sigma_deg = 0.0;
    // The pointing the calibration alone gives for the keyframe's reported pose (the mean over its
    // captures), if known: a frame of the station that does not register starts from its reported
    // pose shifted by (pointing - reported_pointing), the calibration's error at this pose as the
    // keyframe's absolute fit measured it, so only the head's per-move error is left to fit.
    std::optional<Pointing> reported_pointing;
  };
  void Set(const std::string& station, const std::string& camera, Keyframe keyframe);
  const Keyframe* Find(const std::string& station, const std::string& camera) const;
  // Registers `frame_gray` to the stored keyframe; nullopt if there is none.
  std::optional<PoseCorrection> Refine(const std::string& station, const std::string& camera,
                                       const cv::Mat& frame_gray, const Pointing& reported,
                                       const RegistrationOptions& options = {}) const;

 private:
  std::map<std::pair<std::string, std::string>, Keyframe> frames_;
};

}  // namespace icewatch::measure
