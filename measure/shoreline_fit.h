// Absolute pose of a view from the surveyed shoreline. The boundary between the reservoir's
// surface and the land is a curve at known ground positions, so at the right pose the projected
// shoreline lies on the image's colour step there. Why: a reference keyframe's pose otherwise
// rests on the mean of a few reported captures (0.05 deg pointing noise / sqrt(K)); at 250 m from
// an 8 m high camera 0.025 deg of depression is 3 m of range, while the shore's row is located
// to a fraction of a pixel (0.3 px is 0.0015 deg in a 9 deg wide frame), and the fit absorbs
// whatever the calibration left in that view (tilt offset, principal point, roll).
//
// Per boundary sample (every sample_spacing_px along the projected shoreline): the colour
// profile across the projected boundary, the surface's colour from well inside the reservoir,
// and the first step away from it coming from the surface side (the land side may have several:
// gravel, grass, posts). Then a robust Gauss-Newton fit of azimuth, depression and roll
// corrections with a prior on each (a straight far shore fixes depression and roll, not azimuth).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "measure/georef.h"
#include "measure/ptz_pose.h"

namespace icewatch::measure {

struct ShorelineFitOptions {
  double sample_spacing_px = 6.0;  // between boundary samples along the projected shoreline
  // Search half-width along the boundary normal on the first pass: this many depression prior
  // sigmas in pixels, clamped to [min_search_px, max_search_px]; later passes use
  // refine_search_px.
  double search_sigmas = 4.0;
  double min_search_px = 8.0;
  double max_search_px = 40.0;
  double refine_search_px = 6.0;
  int passes = 3;
  double min_step = 24.0;  // RGB distance from the surface's colour that counts as a step
  int min_samples = 30;    // fewer valid samples: not accepted
  // Prior sigma of each angle's correction. Azimuth is weak on a nearly straight shore and
  // trades with roll and depression there: tight. Roll is loose: the GCP calibration's roll can
  // be a tenth of a degree off, and the fit must be free to find it (the data decide it).
  // Degrees, > 0 (bench/ACCURACY_NOTES.md finding 17).
  double azimuth_prior_deg = 0.01;
  double depression_prior_deg = 0.05;
  double roll_prior_deg = 0.2;
  double pixel_sigma_px = 0.3;  // one sample's boundary offset noise
  double huber_px = 0.8;        // robust weights beyond this residual
  double max_correction_deg = 0.3;
  void Check() const;  // throws std::invalid_argument naming the field
};

struct ShorelineFitResult {
  bool accepted = false;
  std::string reason;                                        // why not, when not accepted
  ViewAngles angles;                                         // fitted; the input if not accepted
  Eigen::Vector3d correction_deg = Eigen::Vector3d::Zero();  // azimuth, depression, roll
  Eigen::Vector3d sigma_deg = Eigen::Vector3d::Zero();       // their standard errors
  int samples = 0;      // boundary samples used on the last pass
  double rms_px = 0.0;  // their rms residual after the fit
};

// image: the view's BGR 8UC3 frame. view: its camera (intrinsics, centre) and the starting
// angles. Deterministic; no allocation beyond the samples.
ShorelineFitResult FitViewToShoreline(const cv::Mat& image, const CameraView& view,
                                      const Ring2& shoreline, double surface_up_m,
                                      const ShorelineFitOptions& options = {});

}  // namespace icewatch::measure
