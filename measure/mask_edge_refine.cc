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

cv::Mat1b RefineMaskEdge(const cv::Mat& frame_bgr, const cv::Mat1b& mask,
                         const MaskEdgeRefineOptions& options, MaskEdgeRefineStats* stats) {
  options.Check();
  if (frame_bgr.empty() || frame_bgr.type() != CV_8UC3 || frame_bgr.size() != mask.size()) {
    throw std::invalid_argument("RefineMaskEdge: the frame must be CV_8UC3 and the mask's size");
  }
  cv::Mat1b out = mask.clone();
  if (stats != nullptr) *stats = {};
  const cv::Mat1b ice = mask == kSegIce;
  const cv::Mat1b water = mask == kSegWater;
  // The band: pixels near both classes; everything else works on its bounding box only.
  cv::Mat1b ice_near, water_near;
  cv::dilate(ice, ice_near, Square(options.band_px));
  cv::dilate(water, water_near, Square(options.band_px));
  const cv::Mat1b band = ice_near & water_near & (mask != kSegOutside);
  const cv::Rect box = cv::boundingRect(band);
  if (box.empty()) return out;
  const int pad = options.window_px + 2;
  const cv::Rect roi = (box + cv::Point(-pad, -pad) + cv::Size(2 * pad, 2 * pad)) &
                       cv::Rect(0, 0, mask.cols, mask.rows);

  cv::Mat1f feature = OpponentYellowBlue(frame_bgr(roi));
  if (options.smooth_sigma_px > 0.0) {
    cv::GaussianBlur(feature, feature, cv::Size(), options.smooth_sigma_px,
                     options.smooth_sigma_px, cv::BORDER_REPLICATE);
  }
  // Local class means from box sums at half resolution: they vary slowly, and this is most of
  // the cost.
  cv::Mat1f f_half, ice_half, water_half;
  const cv::Size half((roi.width + 1) / 2, (roi.height + 1) / 2);
  cv::resize(feature, f_half, half, 0, 0, cv::INTER_AREA);
  cv::Mat1f ice_f, water_f;
  ice(roi).convertTo(ice_f, CV_32F, 1.0 / 255.0);
  water(roi).convertTo(water_f, CV_32F, 1.0 / 255.0);
  cv::resize(ice_f, ice_half, half, 0, 0, cv::INTER_AREA);
  cv::resize(water_f, water_half, half, 0, 0, cv::INTER_AREA);
  const int w = std::max(1, options.window_px / 2);
  const cv::Size box_size(2 * w + 1, 2 * w + 1);
  cv::Mat1f ice_sum, water_sum, ice_n, water_n;
  cv::boxFilter(f_half.mul(ice_half), ice_sum, CV_32F, box_size, cv::Point(-1, -1), false);
  cv::boxFilter(f_half.mul(water_half), water_sum, CV_32F, box_size, cv::Point(-1, -1), false);
  cv::boxFilter(ice_half, ice_n, CV_32F, box_size, cv::Point(-1, -1), false);
  cv::boxFilter(water_half, water_n, CV_32F, box_size, cv::Point(-1, -1), false);

  const cv::Mat1b band_roi = band(roi);
  for (int r = 0; r < roi.height; ++r) {
    const unsigned char* b = band_roi.ptr<unsigned char>(r);
    const float* f = feature.ptr<float>(r);
    unsigned char* o = out.ptr<unsigned char>(r + roi.y) + roi.x;
    const int hr = r / 2;
    for (int c = 0; c < roi.width; ++c) {
      if (b[c] == 0) continue;
      const int hc = c / 2;
      const float ni = ice_n(hr, hc), nw = water_n(hr, hc);
      if (ni < 1.0f || nw < 1.0f) continue;  // one class only around here
      if (stats != nullptr) ++stats->band_pixels;
      const double ice_mean = ice_sum(hr, hc) / ni, water_mean = water_sum(hr, hc) / nw;
      const double contrast = ice_mean - water_mean;
      if (std::abs(contrast) < options.min_contrast) continue;
      const double t = (f[c] - water_mean) / contrast;  // 0 at the water's colour, 1 at the ice's
      const unsigned char label = t > options.ice_share ? kSegIce : kSegWater;
      if (label != o[c] && stats != nullptr) ++(label == kSegIce ? stats->to_ice : stats->to_water);
      o[c] = label;
    }
  }
  return out;
}

}  // namespace icewatch::measure
