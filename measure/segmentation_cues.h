// The evidence the segmentation weighs when a frame's water surface is one surface (no split),
// and the per-station memory of how that surface looked when it was known to be open water
// (issue 18). Everything here is relative: to the snow and sky around the surface in the same
// frame, to the surface's own colour, or to the same station's earlier frames. No colour is a
// fixed palette; where the evidence is weak the answer is "undecided", which the ice map treats
// as unobserved.
#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>

namespace icewatch::measure {

// Robust statistics of one surface in CIELAB (L* 0..100, a*, b*) plus texture (local standard
// deviation of L*, in L* units).
struct SurfaceStats {
  long pixels = 0;
  double l = 0.0;           // median L*
  double l_spread = 0.0;    // (p90 - p10) / 2.56 of L*: a robust standard deviation
  double a = 0.0, b = 0.0;  // median a*, b*
  double texture = 0.0;     // median local std of L*
};

// The brightest neutral surfaces next to the water surface in the same frame: snow on the shore,
// a snow-covered bank. Snow on ice and snow on land are one material under one light, so a
// surface as bright as them is snow; one far darker is not.
struct ShoreContext {
  long band_pixels = 0;     // pixels in the band around the ROI (outside it)
  long neutral_pixels = 0;  // of those, neutral (chroma <= neutral_max_chroma)
  double bright_l = 0.0;    // context_bright_quantile of L* over the neutral band pixels
  double near_bright_share =
      0.0;  // share of neutral pixels within context_ice_margin_l of bright_l
  bool has_bright_neutral = false;  // enough neutral pixels, and their bright_l above the ROI's
  // Much of the band is as bright as its bright level: the shore is snow, not a strip of gravel
  // or a patch of snow among trees (whose bright level says nothing of the surface).
  bool snowy = false;
};

// A station's appearance when its surface was known to be open water, for one camera at one pose
// (the daemon keeps one per station and camera in SQLite; the benchmark keeps it in memory).
struct AppearanceReference {
  SurfaceStats open_water;
  int frames = 0;  // how many frames were averaged into it
};

struct SegmentationCueOptions {
  // A surface whose median colour is at least this far from neutral (Lab chroma, a*-b* plane),
  // towards blue or green (b* < 0 or a* < 0 carrying it), is water: snow and ice scatter
  // neutrally (real frames of snow and bare ice: |a*| <= 2.7, b* -0.5..+7.4, issue 18), open
  // water shows the sky's blue and its own green depth. A yellow-brown cast does not count: snow
  // in low sun is yellowish. Range > 0.
  double water_min_chroma = 8.0;
  // Pixels of the band whose chroma is at most this are neutral (snow, grey ice, overcast sky).
  double neutral_max_chroma = 8.0;
  // Width of the band around the ROI (outside it) read for the shore context, as a share of the
  // work image's width: the shore next to the surface, snow banks, the far shore's trees (and
  // the sky where the far shore is thin). Range (0, 1].
  double context_band = 0.1;
  // The band's bright level is this quantile of its neutral pixels' L*: the brightest few
  // percent, so that a snow-covered bank among trees still sets it. Range (0.5, 1).
  double context_bright_quantile = 0.98;
  // The band's neutral pixels count as a context when at least this share of the band is neutral
  // and their bright level is above the ROI's median. Range (0, 1].
  double context_min_neutral_share = 0.05;
  // The shore counts as snow-covered (ShoreContext.snowy) when at least this share of the band's
  // neutral pixels is within context_ice_margin_l of their bright level. Range (0, 1].
  double context_snowy_share = 0.3;
  // A one-class surface at most this many L* below a snow-covered shore's bright neutral level is
  // snow-like: ice. Snow is Lambertian and lit by the same sky as the shore snow; a flat sheet sees
  // a little less sky than a bank facing the camera. L* units, > 0.
  double context_ice_margin_l = 12.0;
  // A one-class surface at least this many L* below a snow-covered shore's bright level is not
  // snow: open water (or bare dark ice, which without a station reference cannot be told from
  // water and is then reported as water). The bright side of a brightness split this far below
  // the band's bright level (snow-covered or not) is no sheet but reflections on water. L*
  // units, > context_ice_margin_l.
  double context_water_margin_l = 25.0;
  // Without context or reference, a neutral surface at least this bright is ice: real open water
  // in daylight stays darker (L* 33-51 over nine real frames under overcast, fog and sun,
  // issue 18) except in glare, which the split handles. L* units, (0, 100].
  double bright_ice_min_l = 62.0;
  // Station reference: a surface within this many reference spreads (per feature, the spread
  // floored at reference_min_spread) of the open-water reference is water.
  double reference_water_sigmas = 3.0;
  double reference_min_spread_l = 2.0;
  double reference_min_spread_ab = 1.5;
  // Station reference: a surface this many L* brighter than the open-water reference, and not
  // bluer, is ice (snow, white or grey ice all outshine the same station's open water under
  // comparable light; the L* spread of the reference is added to the margin). L* units, > 0.
  double reference_ice_margin_l = 10.0;

  // The brightness-edge split (when the clusterings find no split): a threshold on L*, or on
  // L* less the surface's own level along each image row (detrended), read as ice brighter than
  // water only where the two meet at an edge. Open water's brightness changes with the viewing
  // angle, row by row and smoothly (the sky's reflection grows towards grazing); a sheet of snow
  // or ice ends at an edge a few pixels wide. Both sides' median L* differ by at least
  // edge_split_min_dl (L* units, > 0; noise of a camera is 1-3 L*, and dull snow is 5-25 L*
  // brighter than open water beside it, issue 18) ...
  double edge_split_min_dl = 6.0;
  // ... with a Fisher separation (difference of medians over the pooled robust spread, both
  // sides) of at least this (> 0) ...
  double edge_split_min_fisher = 2.0;
  // ... and the median L* gradient across the boundary, over that difference, is at least this
  // (1/px at the work resolution, (0, 1]): 0.25 is an edge within about 4 pixels; a threshold
  // through a smooth ramp has a gradient of the ramp's span over its length (~0.01).
  double edge_split_min_sharpness = 0.25;
  // Detrending: each row's level is this quantile of the row's L* inside the ROI (the darker
  // part: the water when a sheet covers less than the rest of the row), run through a median
  // over edge_split_detrend_rows x the image height. Ranges (0, 0.5] and (0, 0.5].
  double edge_split_detrend_quantile = 0.25;
  double edge_split_detrend_rows = 0.03;
  // Mirror: a darker side that hangs from the ROI's upper border (the far shore) is the
  // mirror image of what stands on that shore (trees, buildings) when, column by column, the
  // dark run below the shoreline is at most mirror_max_ratio x the dark run above it (outside
  // the ROI, darker than the split's threshold) plus 2 px, for at least mirror_min_share of the
  // darker side's pixels. Calm water mirrors the shore at the same angular size about the
  // shoreline; snow and ice do not mirror. Then the split is reflections on water, not ice
  // beside water. Ranges >= 1 and (0, 1].
  double mirror_max_ratio = 1.6;
  double mirror_min_share = 0.6;
  void Check() const;  // throws std::invalid_argument naming the field
};

// A split of a surface by brightness at an edge (FindBrightnessEdgeSplit).
struct BrightnessEdgeSplit {
  bool ok = false;
  std::string why;     // why not (empty when ok)
  bool detrended = false;
  cv::Mat1b ice;       // 255 = brighter side (inside the ROI), same size as the input
  double contrast = 0.0;   // difference of the sides' median L* (detrended: of the residuals)
  double fisher = 0.0;
  double sharpness = 0.0;  // median |grad L*| on the boundary over contrast (1/px)
  double ice_share = 0.0;  // share of the ROI on the brighter side
  double threshold = 0.0;  // on L* or on the residual
};

// Finds a split of the ROI (nonzero) of l (L* 0..100, CV_32F) by brightness, validated by its
// edge (SegmentationCueOptions.edge_split_*); min_share: the smaller side's minimum share of the
// ROI. The plain L* threshold is tried first, then the detrended one.
BrightnessEdgeSplit FindBrightnessEdgeSplit(const cv::Mat1f& l, const cv::Mat1b& roi,
                                            double min_share, const SegmentationCueOptions& o);

// Sharpness of the boundary between the two sides of a split (ice: nonzero where the brighter
// side is, inside roi): the median L* gradient magnitude (per pixel, after a 5x5 Gaussian) on
// the boundary, over contrast (L*, > 0); the labels are first cleaned of specks by a 5x5 median
// so that isolated misclassified pixels do not count as boundary. 0 when there is no boundary.
// A sheet ends at an edge (edge_split_min_sharpness and above); the brightening of open water
// towards grazing (sky reflection, Fresnel) and haze over one sheet are ramps (~0.01-0.15).
double SplitBoundarySharpness(const cv::Mat1f& l, const cv::Mat1b& roi, const cv::Mat1b& ice,
                              double contrast);

// Share of the darker side's pixels (dark: nonzero inside roi) that mirror the shore above the
// ROI's upper border (SegmentationCueOptions.mirror_*). l: L* of the whole image (CV_32F),
// the rows above the ROI included; dark_above_l: pixels above the border darker than this count
// as the shore's dark objects.
double MirrorShare(const cv::Mat1f& l, const cv::Mat1b& roi, const cv::Mat1b& dark,
                   double dark_above_l, const SegmentationCueOptions& o);

// Distance of a surface from the open-water reference in reference spreads (MatchesOpenWater
// holds when it is at most reference_water_sigmas).
double OpenWaterDistance(const SurfaceStats& surface, const AppearanceReference& reference,
                         const SegmentationCueOptions& o);

// The references of a site, one per (station, camera).
class AppearanceStore {
 public:
  const AppearanceReference* Find(const std::string& station, const std::string& camera) const;
  // Folds a frame's open-water surface into (station, camera)'s reference.
  void AddOpenWater(const std::string& station, const std::string& camera,
                    const SurfaceStats& open_water);
  std::size_t size() const { return refs_.size(); }

 private:
  std::map<std::pair<std::string, std::string>, AppearanceReference> refs_;
};

enum class SurfaceVerdict { kIce, kWater, kUndecided };

struct SurfaceDecision {
  SurfaceVerdict verdict = SurfaceVerdict::kUndecided;
  std::string why;  // for logs and JSON
};

// Decides a one-class surface from its statistics, the shore context and, if the station has
// one, its open-water reference (the strongest cue when present).
SurfaceDecision DecideOneClassSurface(const SurfaceStats& surface, const ShoreContext& context,
                                      const AppearanceReference* reference,
                                      const SegmentationCueOptions& options);

// Whether `surface` (e.g. the water side of a split) matches the open-water reference.
bool MatchesOpenWater(const SurfaceStats& surface, const AppearanceReference& reference,
                      const SegmentationCueOptions& options);

// Colour distance of a surface from neutral towards blue/green: hypot(a, b) with a positive
// (red) and b positive (yellow) parts left out.
double WaterChroma(const SurfaceStats& s);

// The shore context of a frame: bgr is the work image (CV_8UC3), roi its CV_8U mask (nonzero =
// water surface). Reads only pixels outside the ROI within the band.
ShoreContext MeasureShoreContext(const cv::Mat& bgr, const cv::Mat1b& roi, double roi_median_l,
                                 const SegmentationCueOptions& options);

// Folds a frame's open-water surface into a reference (a running mean over frames).
void AddToReference(const SurfaceStats& open_water, AppearanceReference* reference);

}  // namespace icewatch::measure
