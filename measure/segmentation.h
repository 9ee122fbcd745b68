// Ice / water classification inside the reservoir region of one frame (DESIGN.md section 1).
// Classical, per-frame adaptive: colour + brightness + local texture features, a two-cluster
// split inside the ROI that is kept only when the clusters really differ (open water or full
// ice cover must come out as one class), then morphology and small-component removal. A split
// rests on colour (ice neutral, water bluer) or, failing that, on brightness (ice brighter than
// dark water, both near neutral); a one-class surface is decided by the cues of
// measure/segmentation_cues.h (the station's open-water reference, colour, the snow on the shore,
// brightness) or left undecided (mask 0 inside the ROI: unobserved for the ice map).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "measure/segmentation_cues.h"

namespace icewatch::measure {

// Mask codes (CV_8U) used by the segmentation, the edge extraction and the CLI.
enum SegLabel : unsigned char { kSegOutside = 0, kSegWater = 1, kSegIce = 2 };

struct SegmentationOptions {
  // Features are computed on a copy scaled so that its width is at most this (speed); the mask
  // is returned at full resolution. 0 keeps the full resolution.
  int work_width = 960;
  // Half size of the local texture window in work pixels.
  int texture_radius = 3;
  // Clustering feature weights (features in Lab units: L 0..100, a, b; texture = local std of L).
  double weight_l = 0.35;
  double weight_texture = 3.0;
  double weight_a = 1.0;
  double weight_b = 2.0;
  // Two clusters are an ice/water split only if the ice candidate (the less blue one) is at
  // least this much less blue (Lab b units) than the water, and itself nearly neutral. Neutral
  // clusters (|a|, |b| <= ice_max_chroma) are never water.
  double min_split_db = 4.0;
  double ice_max_chroma = 4.5;  // |a|, |b| of ice (snow, grey ice) under daylight
  // Minimum Fisher separation (difference of means over pooled std) along the split axis.
  double min_split_fisher = 1.6;
  // Minimum share of the ROI in the smaller cluster for a split to be kept.
  double min_cluster_fraction = 0.01;
  // A split on brightness alone (when colour gives none): the ice candidate, the brightest
  // cluster, is at least this many L* brighter than every water cluster, near neutral
  // (cues.neutral_max_chroma) and not sparkling (texture at most twice the water's + 1).
  // Snow and ice scatter 0.5-0.9 of the light, dark open water a few percent plus the sky's
  // reflection (real frames: ice L* 53-62 beside water L* 33-35, issue 18). L* units, > 0.
  double min_split_dl = 15.0;
  // A brightness split whose darker side lies mostly (wet_margin_share of it) within
  // wet_margin_rows x the work image's height of the ROI's border is a wet or shaded margin of a
  // sheet along the shore, not open water: slush at the shore is as dark as open water, but open
  // water beside a sheet is a region, not a rim. Ranges (0, 0.5] and (0, 1].
  double wet_margin_rows = 0.03;
  double wet_margin_share = 0.8;
  // The one-class decision and the shore context (measure/segmentation_cues.h).
  SegmentationCueOptions cues;
  // Glare: pixels this much brighter (L units) than the ice cluster and sparkling (texture over
  // twice the ice's) are sun glint on water, not ice.
  double glare_l_margin = 25.0;
  // Morphological opening/closing radius (work pixels) and the minimum component area as a
  // share of the ROI (smaller islands are absorbed by their surroundings).
  int morph_radius = 2;
  double min_component_fraction = 0.002;
  // The shore (the ROI's border) is not an ice/water boundary: ice the opening removed only
  // because it is thin against the shore is put back where it touches ice the opening kept and
  // is at most this many work pixels (the corner where an ice edge meets the shore, seen from
  // afar as a sliver of a few rows), not a long line along the shore (mixed shore pixels, a
  // water strip at the resolution limit). Work pixels, >= 0; 0 disables it (how the value was
  // chosen: bench/ACCURACY_NOTES.md finding 18).
  int max_shore_rescue_px = 200;
  // Ice the opening removed that touches ice it kept and is at most this many work pixels is put
  // back: the thin tip of a floe or a lead's narrow end, a few rows tall in a far view, is ice
  // (0 disables it).
  int max_tip_rescue_px = 200;
  // A water component under min_component_fraction that touches the ROI's border (the shore)
  // and is blue (mean Lab b* at most this) is kept: a narrow water strip between shore ice and
  // the shore breaks into pieces under the minimum and would be filled as ice. Land that leaks
  // into the ROI is yellowish (b* > 0) and is still absorbed. Lab b* units; below -128 (b*'s
  // range) it keeps nothing (bench/ACCURACY_NOTES.md finding 25).
  double shore_water_max_b = -3.0;
  // Deterministic clustering.
  int kmeans_attempts = 3;
  unsigned seed = 12345;

  // Throws std::invalid_argument naming the field and value.
  void Check() const;
};

struct SegmentationStats {
  long roi_pixels = 0;
  long ice_pixels = 0;
  long water_pixels = 0;
  long undecided_pixels = 0;  // inside the ROI but neither class (removed or ambiguous)
  double ice_fraction = 0.0;  // ice / (ice + water); 0 with an empty ROI
  bool split = false;         // two classes found (false: the ROI is one class)
  std::string decision;       // short reason for the decision, for logs and JSON
  double ice_mean_l = 0.0;    // mean Lab L (0..100) of each class; 0 if absent
  double water_mean_l = 0.0;
  double fisher = 0.0;         // separation of the two clusters before the decision
  bool by_brightness = false;  // the split rests on brightness (no colour contrast)
  SurfaceStats surface;        // the whole ROI
  SurfaceStats water;          // the pixels labelled water (pixels 0 when none)
  ShoreContext context;        // the snow around the ROI, if any
  double seconds = 0.0;        // wall time of the call
};

struct SegmentationResult {
  cv::Mat1b mask;  // same size as the frame, SegLabel codes
  SegmentationStats stats;
};

// frame_bgr: CV_8UC3. roi: CV_8U, same size, nonzero = reservoir surface (empty Mat: the whole
// frame). reference: the station's open-water appearance for this camera and pose, if known
// (nullptr: none). Throws std::invalid_argument on mismatched or empty inputs.
SegmentationResult SegmentIce(const cv::Mat& frame_bgr, const cv::Mat& roi,
                              const SegmentationOptions& options = {},
                              const AppearanceReference* reference = nullptr);

// Share of the pixels where both masks are inside (non-zero) on which they agree.
double MaskAgreement(const cv::Mat1b& a, const cv::Mat1b& b);
// Intersection over union of (a == label) and (b == label), over pixels where valid != 0 (empty
// valid: all pixels). 1 when both are empty.
double LabelIoU(const cv::Mat1b& a, const cv::Mat1b& b, unsigned char label_a,
                unsigned char label_b, const cv::Mat& valid = cv::Mat());

}  // namespace icewatch::measure
