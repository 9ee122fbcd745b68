// The segmentation on real camera frames (issue 18): a manifest lists frames, each with the
// water-surface ROI and either a pixel label or an image-level expectation, and the benchmark
// prints, per frame, the ice share of the ROI (and the ice IoU against a label) beside the
// issue's targets.
//
// Manifest (JSON, format "icewatch-real-images/1"):
//   {"format": "icewatch-real-images/1",
//    "base": "DIR",            // optional: image paths are relative to it; itself relative to
//                              // the manifest's folder (default: the manifest's folder)
//    "frames": [{
//      "name": "stmoritz-melt",          // unique
//      "image": "F.png",                 // 8-bit colour (grey is converted)
//      "roi": "F_roi.png",               // 8-bit, nonzero = water surface to analyse
//      "label": "F_label.png",           // optional: 0 outside, 1 water, 2 ice (truth)
//      "expect": "ice" | "water",        // optional instead of a label: the whole ROI is one class
//      "reference": "F_ref.png",         // optional: another method's mask (same codes), NOT
//                                        // truth: its agreement is printed as information
//      "note": "..."}]}                  // optional, printed
// A frame needs a label, an expectation or a reference; one with only a reference has no target
// (its line shows the agreement and "-" for pass).
//
// Targets (issue 18): an "ice" frame (uniform snow or ice cover) >= 90 % of its ROI ice; a
// "water" frame <= 2 % ice; a labelled frame ice IoU >= 0.85. Undecided pixels count as not ice.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "measure/segmentation.h"

namespace icewatch::bench {

// Any problem with a manifest or a file it names; what() names the manifest, the frame and field.
class ManifestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RealFrame {
  std::string name;
  std::string image_path, roi_path;  // resolved
  std::string label_path;            // resolved, empty if none
  std::string reference_path;        // resolved, empty if none
  std::string expect;                // "", "ice" or "water"
  std::string note;
};

// Reads and validates a manifest (every named file must exist).
std::vector<RealFrame> LoadRealImageManifest(const std::string& path);

// The segmentation under test: frame (CV_8UC3) and ROI (CV_8U) in, the mask and stats out.
using SegmentFn =
    std::function<measure::SegmentationResult(const cv::Mat& frame_bgr, const cv::Mat1b& roi)>;

struct RealFrameResult {
  std::string name, expect, decision, note;
  bool labelled = false;
  long roi_pixels = 0;
  double ice_share = 0.0;                     // ice pixels / ROI pixels
  double undecided_share = 0.0;               // undecided / ROI
  std::optional<double> ice_iou;              // against the label, over label != 0
  std::optional<double> label_ice_share;      // the label's ice / its decided pixels
  std::optional<double> reference_agreement;  // share of pixels both decide where they agree
  bool judged = false;                        // it has a label or an expectation
  bool pass = false;  // judged and the target (expectation and/or IoU) is met
  cv::Mat image;      // the frame as read, for overlays
  cv::Mat1b mask;     // the segmentation's mask (kSeg codes), for overlays
  cv::Mat1b roi;
};

struct RealImagesReport {
  std::vector<RealFrameResult> frames;
  int passed = 0;
  int judged = 0;
  double mean_labelled_iou = 0.0;  // 0 when no frame is labelled
};

// Thrown (ManifestError) when an image cannot be read or sizes differ.
RealImagesReport RunRealImages(const std::vector<RealFrame>& frames, const SegmentFn& segment);

std::string RealImagesTable(const RealImagesReport& report);
nlohmann::json RealImagesJson(const RealImagesReport& report);

// The frame with ice tinted magenta, water tinted blue, undecided left as is, and the ROI's
// outline in yellow; scaled to at most max_width (0: full size).
cv::Mat RealFrameOverlay(const RealFrameResult& result, int max_width);

}  // namespace icewatch::bench
