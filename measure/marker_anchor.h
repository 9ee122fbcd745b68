// Absolute pointing of one frame from the surveyed GCP markers it happens to show. A marker is a
// point of known ENU position found to a fraction of a pixel, in fog as in clear air (its black
// and white squares keep their contrast at the ranges a patrol zooms to), so one marker fixes the
// frame's azimuth and depression without the keyframe (which fog defeats: the land's texture
// fades) or the shoreline (whose colour step fog and slush blur). Roll is kept: one point cannot
// tell it, and the head does not roll between moves.
//
// Each known marker is looked for in a window around where the starting pose projects it (the
// pose is within a few tenths of a degree), so a frame without markers costs a few projections.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "measure/georef.h"
#include "measure/ptz_pose.h"

namespace icewatch::measure {

// A GCP target of the site: its ArUco id (DICT_4X4_50) and the surveyed ENU of its centre.
struct SurveyedMarker {
  std::string gcp_id;
  int marker_id = -1;
  Eigen::Vector3d center_in_enu = Eigen::Vector3d::Zero();
};

struct MarkerAnchorOptions {
  // Markers smaller than this are not used: the centre of a 9 px marker is still good to a few
  // tenths of a pixel; below that the ArUco decoding fails anyway.
  double min_side_px = 8.0;
  // Search window around the predicted centre: this many degrees of pointing error, at least
  // min_window_px on each side.
  double search_deg = 0.4;
  int min_window_px = 48;
  // The correction (azimuth, depression) larger than this is not trusted (the head's pointing
  // is within ~0.2 deg once calibrated).
  double max_correction_deg = 0.3;
  // With several markers, the fit's rms residual above this rejects the anchor (a marker moved,
  // or a wrong decoding).
  double max_rms_px = 2.0;
  // One marker centre's noise, for the reported standard errors.
  double pixel_sigma_px = 0.3;
  void Check() const;  // throws std::invalid_argument naming the field
};

struct MarkerAnchorResult {
  bool accepted = false;
  std::string reason;  // why not, when not accepted; "ok" otherwise
  ViewAngles angles;   // anchored; the input if not accepted
  Eigen::Vector2d correction_deg = Eigen::Vector2d::Zero();  // azimuth, depression
  Eigen::Vector2d sigma_deg = Eigen::Vector2d::Zero();       // their standard errors
  std::vector<std::string> gcp_ids;                          // the markers used
  double rms_px = 0.0;                                       // residual after the fit
};

// image: the view's BGR 8UC3 (or grey) frame; view: its camera and starting angles.
MarkerAnchorResult AnchorViewToMarkers(const cv::Mat& image, const CameraView& view,
                                       const std::vector<SurveyedMarker>& markers,
                                       const MarkerAnchorOptions& options = {});

}  // namespace icewatch::measure
