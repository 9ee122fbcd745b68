#include "sim/textures.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace icewatch::sim {

NoiseTexture MakeNoiseTexture(int size, double cell_m, std::uint64_t seed,
                              const std::vector<double>& blur_sigmas_px) {
  cv::RNG rng(seed);
  cv::Mat sum(size, size, CV_32F, cv::Scalar(0));
  for (double sigma : blur_sigmas_px) {
    cv::Mat white(size, size, CV_32F);
    rng.fill(white, cv::RNG::UNIFORM, -1.0, 1.0);
    // Pad by wrapping, blur, crop: the result tiles seamlessly.
    const int pad = std::min(size, static_cast<int>(3.0 * sigma) + 1);
    cv::Mat padded, blurred;
    cv::copyMakeBorder(white, padded, pad, pad, pad, pad, cv::BORDER_WRAP);
    cv::GaussianBlur(padded, blurred, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
    cv::Mat smooth = blurred(cv::Rect(pad, pad, size, size));
    // Blur shrinks the amplitude; normalise each octave to unit std.
    cv::Scalar mean, stddev;
    cv::meanStdDev(smooth, mean, stddev);
    sum += (smooth - mean[0]) / std::max(1e-9, stddev[0]);
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(sum, mean, stddev);
  NoiseTexture tex;
  tex.cell_m = cell_m;
  cv::Mat base;
  sum.convertTo(base, CV_8U, 40.0 / std::max(1e-9, stddev[0]), 128.0 - 40.0 * mean[0] / std::max(1e-9, stddev[0]));
  tex.levels.push_back(base);
  while (tex.levels.back().cols > 8) {
    cv::Mat half;
    cv::resize(tex.levels.back(), half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    tex.levels.push_back(half);
  }
  return tex;
}

TextureSampler::TextureSampler(const NoiseTexture& tex) : inv_cell_m_(1.0 / tex.cell_m) {
  if (tex.levels.empty() || tex.levels.size() > levels_.size()) {
    throw std::invalid_argument("TextureSampler: texture has " +
                                std::to_string(tex.levels.size()) + " levels");
  }
  last_ = static_cast<int>(tex.levels.size()) - 1;
  for (int k = 0; k <= last_; ++k) {
    const cv::Mat& m = tex.levels[k];
    int shift = 0;
    while ((1 << shift) < m.cols) ++shift;
    if (m.type() != CV_8U || !m.isContinuous() || m.rows != m.cols || (1 << shift) != m.cols) {
      throw std::invalid_argument("TextureSampler: level " + std::to_string(k) +
                                  " is not a continuous power-of-two square CV_8U image");
    }
    levels_[k] = {m.ptr<std::uint8_t>(0), m.cols - 1, shift, 1.0 / (tex.cell_m * (1 << k))};
  }
}

}  // namespace icewatch::sim
