// Moves the ice/water boundary of a segmentation mask onto the image's colour step at full
// resolution. The clustering runs at a reduced working width and its boundary pixels are mixed
// (colour, texture window), which leaves the mask's edge about a pixel off the true edge; at
// 300 m a pixel is a metre on the ground. Near the boundary each pixel is re-decided at full
// resolution on its blue-yellow opponent colour ((R + G) / 2 - B) against the midpoint of the two
// classes' LOCAL means (a window around the pixel). Colour, not brightness: ice of every kind is
// nearly neutral while water reflects the sky, and the wet margin of an ice sheet is darker than
// the ice but as neutral, so a brightness threshold would cut through the margin (and grazing
// water can be brighter than ice). Local, because fog and the sky's reflection vary across a
// frame. Where the local colour contrast is too weak (fog), the clustering's label is kept.
#pragma once

#include <opencv2/core.hpp>

namespace icewatch::measure {

struct MaskEdgeRefineOptions {
  int band_px = 3;    // pixels re-decided: within this distance of the mask's boundary
  int window_px = 8;  // half size of the window for the local class means
  double smooth_sigma_px = 0.7;  // pre-smoothing of the colour feature against sensor noise
  // Threshold = water mean + this share of (ice mean - water mean).
  double ice_share = 0.5;
  // Where the local class means differ by less than this (opponent colour, 8-bit levels) the
  // label is kept: no colour edge to snap to.
  double min_contrast = 6.0;
  // The local class means from the pixels outside the band only: the band's labels are the
  // clustering's (about a pixel off), and its mislabelled, mixed pixels pull the two means
  // towards each other (the measured edge offsets: bench/ACCURACY_NOTES.md finding 19).
  bool means_outside_band = true;
  void Check() const;  // throws std::invalid_argument naming the field and value
};

struct MaskEdgeRefineStats {
  long band_pixels = 0;  // pixels examined
  long to_ice = 0;       // water -> ice
  long to_water = 0;     // ice -> water
};

// frame_bgr: CV_8UC3; mask: SegLabel codes of the same size (kSegOutside pixels are never
// changed, nor made). Returns the refined mask (a new Mat); the input is not modified.
cv::Mat1b RefineMaskEdge(const cv::Mat& frame_bgr, const cv::Mat1b& mask,
                         const MaskEdgeRefineOptions& options = {},
                         MaskEdgeRefineStats* stats = nullptr);

}  // namespace icewatch::measure
