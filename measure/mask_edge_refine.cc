#include "measure/mask_edge_refine.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "measure/segmentation.h"

namespace icewatch::measure {

namespace {

void Require(bool ok, const char* field, double value, const char* expected) {
  if (!ok) {
    throw std::invalid_argument(std::string("MaskEdgeRefineOptions.") + field + ": " +
                                std::to_string(value) + ", expected " + expected);
  }
}

cv::Mat Square(int half) { return cv::Mat::ones(2 * half + 1, 2 * half + 1, CV_8U); }

// (R + G) / 2 - B per pixel: > 0 yellowish, < 0 bluish.
cv::Mat1f OpponentYellowBlue(const cv::Mat& bgr) {
  cv::Mat1f out(bgr.size());
  for (int r = 0; r < bgr.rows; ++r) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(r);
    float* o = out.ptr<float>(r);
    for (int c = 0; c < bgr.cols; ++c) {
      o[c] = 0.5f * (static_cast<float>(p[c][2]) + static_cast<float>(p[c][1])) -
             static_cast<float>(p[c][0]);
    }
  }
  return out;
}

}  // namespace

void MaskEdgeRefineOptions::Check() const {
  Require(band_px >= 1 && band_px <= 16, "band_px", band_px, "1..16");
  Require(window_px >= 2 && window_px <= 64, "window_px", window_px, "2..64");
  Require(smooth_sigma_px >= 0.0 && smooth_sigma_px <= 5.0, "smooth_sigma_px", smooth_sigma_px,
          "0..5");
  Require(ice_share > 0.0 && ice_share < 1.0, "ice_share", ice_share, "0 < share < 1");
  Require(min_contrast >= 0.0, "min_contrast", min_contrast, ">= 0");
}

namespace {

constexpr int kTile = 32;

// Re-decides the band pixels of one tile (`tile`, in frame coordinates) from the region around
// it that the band and the local-mean windows reach. Writes only inside the tile.
void RefineTile(const cv::Mat& frame_bgr, const cv::Mat1b& mask, const cv::Rect& tile,
                const MaskEdgeRefineOptions& options, cv::Mat1b* out, MaskEdgeRefineStats* stats) {
  const int pad = options.band_px + options.window_px + 2;
  const cv::Rect region = (tile + cv::Point(-pad, -pad) + cv::Size(2 * pad, 2 * pad)) &
                          cv::Rect(0, 0, mask.cols, mask.rows);
  const cv::Mat1b m = mask(region);
  cv::Mat1b ice = m == kSegIce;
  cv::Mat1b water = m == kSegWater;
  cv::Mat1b ice_near, water_near;
  cv::dilate(ice, ice_near, Square(options.band_px));
  cv::dilate(water, water_near, Square(options.band_px));
  cv::Mat1f feature = OpponentYellowBlue(frame_bgr(region));
  if (options.smooth_sigma_px > 0.0) {
    cv::GaussianBlur(feature, feature, cv::Size(), options.smooth_sigma_px,
                     options.smooth_sigma_px, cv::BORDER_REPLICATE);
  }
  // Local class means: box sums of the feature over each class divided by the class counts.
  cv::Mat1f ice_f, water_f;
  if (options.means_outside_band) {
    ice.setTo(0, water_near);
    water.setTo(0, ice_near);
  }
  ice.convertTo(ice_f, CV_32F, 1.0 / 255.0);
  water.convertTo(water_f, CV_32F, 1.0 / 255.0);
  const cv::Size box(2 * options.window_px + 1, 2 * options.window_px + 1);
  cv::Mat1f ice_sum, water_sum, ice_n, water_n;
  cv::boxFilter(feature.mul(ice_f), ice_sum, CV_32F, box, cv::Point(-1, -1), false);
  cv::boxFilter(feature.mul(water_f), water_sum, CV_32F, box, cv::Point(-1, -1), false);
  cv::boxFilter(ice_f, ice_n, CV_32F, box, cv::Point(-1, -1), false);
  cv::boxFilter(water_f, water_n, CV_32F, box, cv::Point(-1, -1), false);

  const int r0 = tile.y - region.y, c0 = tile.x - region.x;
  for (int r = r0; r < r0 + tile.height; ++r) {
    const unsigned char* mi = m.ptr<unsigned char>(r);
    const unsigned char* in = ice_near.ptr<unsigned char>(r);
    const unsigned char* wn = water_near.ptr<unsigned char>(r);
    const float* f = feature.ptr<float>(r);
    unsigned char* o = out->ptr<unsigned char>(r + region.y) + region.x;
    for (int c = c0; c < c0 + tile.width; ++c) {
      if (mi[c] == kSegOutside || in[c] == 0 || wn[c] == 0) continue;
      const float ni = ice_n(r, c), nw = water_n(r, c);
      if (ni < 1.0f || nw < 1.0f) continue;  // one class only around here
      if (stats != nullptr) ++stats->band_pixels;
      const double ice_mean = ice_sum(r, c) / ni, water_mean = water_sum(r, c) / nw;
      const double contrast = ice_mean - water_mean;
      if (std::abs(contrast) < options.min_contrast) continue;
      const double t = (f[c] - water_mean) / contrast;  // 0 at the water's colour, 1 at the ice's
      const unsigned char label = t > options.ice_share ? kSegIce : kSegWater;
      if (label != o[c] && stats != nullptr) ++(label == kSegIce ? stats->to_ice : stats->to_water);
      o[c] = label;
    }
  }
}

}  // namespace

cv::Mat1b RefineMaskEdge(const cv::Mat& frame_bgr, const cv::Mat1b& mask,
                         const MaskEdgeRefineOptions& options, MaskEdgeRefineStats* stats) {
  options.Check();
  if (frame_bgr.empty() || frame_bgr.type() != CV_8UC3 || frame_bgr.size() != mask.size()) {
    throw std::invalid_argument("RefineMaskEdge: the frame must be CV_8UC3 and the mask's size");
  }
  cv::Mat1b out = mask.clone();
  if (stats != nullptr) *stats = {};
  // Edges are a small part of a frame: find the tiles that hold both classes (one pass over the
  // mask), then work only on those and their neighbours (a boundary on a tile border has its
  // band in both).
  const int tiles_x = (mask.cols + kTile - 1) / kTile, tiles_y = (mask.rows + kTile - 1) / kTile;
  cv::Mat1b has(tiles_y, tiles_x, static_cast<unsigned char>(0));  // bit 1 ice, bit 2 water
  for (int r = 0; r < mask.rows; ++r) {
    const unsigned char* p = mask.ptr<unsigned char>(r);
    unsigned char* h = has.ptr<unsigned char>(r / kTile);
    for (int c = 0; c < mask.cols; ++c) {
      if (p[c] == kSegIce) h[c / kTile] |= 1;
      if (p[c] == kSegWater) h[c / kTile] |= 2;
    }
  }
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      if (has(ty, tx) == 0) continue;
      unsigned char around = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int y = ty + dy, x = tx + dx;
          if (y >= 0 && y < tiles_y && x >= 0 && x < tiles_x) around |= has(y, x);
        }
      }
      if (around != 3) continue;
      const cv::Rect tile = cv::Rect(tx * kTile, ty * kTile, kTile, kTile) &
                            cv::Rect(0, 0, mask.cols, mask.rows);
      RefineTile(frame_bgr, mask, tile, options, &out, stats);
    }
  }
  return out;
}

}  // namespace icewatch::measure
