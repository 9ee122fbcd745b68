#include "measure/mask_edge_refine.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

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
void RefineTile(const cv::Mat& frame_bgr, const cv::Mat1b& mask, const cv::Mat& smooth_kernel,
                const cv::Rect& tile, const MaskEdgeRefineOptions& options, cv::Mat1b* out,
                MaskEdgeRefineStats* stats) {
  const int pad = options.band_px + options.window_px + 2;
  const cv::Rect region = (tile + cv::Point(-pad, -pad) + cv::Size(2 * pad, 2 * pad)) &
                          cv::Rect(0, 0, mask.cols, mask.rows);
  const cv::Mat1b m = mask(region);
  const cv::Mat1b ice = m == kSegIce, water = m == kSegWater;
  cv::Mat1b ice_near, water_near;
  cv::dilate(ice, ice_near, Square(options.band_px));
  cv::dilate(water, water_near, Square(options.band_px));
  cv::Mat1f feature = OpponentYellowBlue(frame_bgr(region));
  if (!smooth_kernel.empty()) {
    cv::sepFilter2D(feature, feature, CV_32F, smooth_kernel, smooth_kernel, cv::Point(-1, -1), 0,
                    cv::BORDER_REPLICATE);
  }
  // Local class means: box sums of (feature x class, class) divided by the class counts, the
  // four layers in one 4-channel filter.
  cv::Mat4f layered(region.size());
  for (int r = 0; r < region.height; ++r) {
    const unsigned char* pi = ice[r];
    const unsigned char* pw = water[r];
    const unsigned char* in = ice_near[r];
    const unsigned char* wn = water_near[r];
    const float* f = feature[r];
    cv::Vec4f* o = layered[r];
    for (int c = 0; c < region.width; ++c) {
      bool is_ice = pi[c] != 0, is_water = pw[c] != 0;
      if (options.means_outside_band) {
        is_ice = is_ice && wn[c] == 0;
        is_water = is_water && in[c] == 0;
      }
      o[c] = cv::Vec4f(is_ice ? f[c] : 0.0f, is_water ? f[c] : 0.0f, is_ice ? 1.0f : 0.0f,
                       is_water ? 1.0f : 0.0f);
    }
  }
  cv::Mat4f sums;
  const cv::Size box(2 * options.window_px + 1, 2 * options.window_px + 1);
  cv::boxFilter(layered, sums, CV_32F, box, cv::Point(-1, -1), false);

  const int r0 = tile.y - region.y, c0 = tile.x - region.x;
  for (int r = r0; r < r0 + tile.height; ++r) {
    const unsigned char* mi = m[r];
    const unsigned char* in = ice_near[r];
    const unsigned char* wn = water_near[r];
    const float* f = feature[r];
    const cv::Vec4f* s = sums[r];
    unsigned char* o = out->ptr<unsigned char>(r + region.y) + region.x;
    for (int c = c0; c < c0 + tile.width; ++c) {
      if (mi[c] == kSegOutside || in[c] == 0 || wn[c] == 0) continue;
      const float ni = s[c][2], nw = s[c][3];
      if (ni < 1.0f || nw < 1.0f) continue;  // one class only around here
      if (stats != nullptr) ++stats->band_pixels;
      const double ice_mean = s[c][0] / ni, water_mean = s[c][1] / nw;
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
  // Edges are a small part of a frame: only the tiles whose rectangle grown by band_px holds
  // both classes can hold a band pixel (one pass over the mask).
  const int band = std::min(options.band_px, kTile);
  const int tiles_x = (mask.cols + kTile - 1) / kTile, tiles_y = (mask.rows + kTile - 1) / kTile;
  cv::Mat1b has(tiles_y, tiles_x, static_cast<unsigned char>(0));  // bit 1 ice, bit 2 water
  std::vector<unsigned char> row_has(static_cast<std::size_t>(tiles_x));
  for (int r = 0; r < mask.rows; ++r) {
    std::fill(row_has.begin(), row_has.end(), 0);
    const unsigned char* p = mask[r];
    for (int c = 0; c < mask.cols; ++c) {
      const unsigned char v = p[c] == kSegIce ? 1 : p[c] == kSegWater ? 2 : 0;
      if (v == 0) continue;
      const int tx = c / kTile, cx = c % kTile;
      row_has[tx] |= v;
      if (cx < band && tx > 0) row_has[tx - 1] |= v;
      if (cx >= kTile - band && tx + 1 < tiles_x) row_has[tx + 1] |= v;
    }
    const int ty = r / kTile, ry = r % kTile;
    for (int tx = 0; tx < tiles_x; ++tx) {
      has(ty, tx) |= row_has[tx];
      if (ry < band && ty > 0) has(ty - 1, tx) |= row_has[tx];
      if (ry >= kTile - band && ty + 1 < tiles_y) has(ty + 1, tx) |= row_has[tx];
    }
  }
  cv::Mat smooth_kernel;
  if (options.smooth_sigma_px > 0.0) {
    // GaussianBlur's own kernel size for a float image, built once rather than per tile.
    const int ksize = 2 * cvRound(options.smooth_sigma_px * 4.0) + 1;
    smooth_kernel = cv::getGaussianKernel(ksize, options.smooth_sigma_px, CV_32F);
  }
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      if (has(ty, tx) != 3) continue;
      const cv::Rect tile = cv::Rect(tx * kTile, ty * kTile, kTile, kTile) &
                            cv::Rect(0, 0, mask.cols, mask.rows);
      RefineTile(frame_bgr, mask, smooth_kernel, tile, options, &out, stats);
    }
  }
  return out;
}

}  // namespace icewatch::measure
