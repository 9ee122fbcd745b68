// Internal to measure/registration.cc: Euclidean image alignment of a frame to a keyframe on a
// masked region by an inverse-compositional Gauss-Newton (Lucas-Kanade) with a per-iteration
// gain/bias fit, coarse to fine. Why not cv::findTransformECC: ECC re-warps and re-differentiates
// the whole image every iteration at every level (about 0.6 s for a 1080p shore strip); here
// the keyframe's gradients, Jacobian and Hessian are computed once per level, and the finer
// levels use only the land pixels with the strongest gradients (they carry nearly all of the
// information), so an iteration costs one bilinear sample per selected pixel.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace icewatch::measure::internal {

struct DirectAlignOptions {
  int pyramid_levels = 3;     // levels below full resolution
  int finest_level = 0;       // finest level aligned (0 = full resolution)
  int max_iterations = 60;    // Gauss-Newton iterations per level
  double eps_px = 1e-3;       // convergence: largest motion of a selected pixel in an update
  int max_points = 60000;     // selected pixels per level (strongest gradients)
  double min_point_fraction = 0.15;  // keep at least this share of the mask's pixels per level
  // Translation (frame - keyframe, full-resolution pixels) the alignment starts from.
  cv::Vec2d initial_shift_px{0.0, 0.0};
};

struct DirectAlignResult {
  bool ok = false;
  cv::Matx23d key_to_frame = cv::Matx23d(1, 0, 0, 0, 1, 0);  // in the images' coordinates
  double correlation = 0.0;  // zero-mean normalised correlation on the selected pixels
  std::string failure;
};

// keyframe, frame: CV_8U, same size; mask: CV_8U (nonzero = use), keyframe coordinates.
DirectAlignResult AlignEuclidean(const cv::Mat& keyframe, const cv::Mat& frame,
                                 const cv::Mat& mask, const DirectAlignOptions& options);

}  // namespace icewatch::measure::internal
