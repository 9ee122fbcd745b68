// Tileable procedural noise textures with a mip pyramid (so distant ground does not sparkle).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace icewatch::sim {

struct NoiseTexture {
  std::vector<cv::Mat> levels;  // CV_8U, level k is (size >> k) square, power of two
  double cell_m = 0.25;         // texel size at level 0
};

// Sum of blurred white noise at a few scales (wrap-around, so it tiles); mean ~128.
NoiseTexture MakeNoiseTexture(int size, double cell_m, std::uint64_t seed,
                              const std::vector<double>& blur_sigmas_px);

// Texel value 0..255 at ground point (e, n) for a pixel footprint of footprint_m metres.
inline int SampleTexture(const NoiseTexture& tex, double e, double n, double footprint_m) {
  double ratio = footprint_m / tex.cell_m;
  int level = 0;
  const int last = static_cast<int>(tex.levels.size()) - 1;
  while (ratio > 1.0 && level < last) {
    ratio *= 0.5;
    ++level;
  }
  const cv::Mat& m = tex.levels[level];
  const double inv = 1.0 / (tex.cell_m * (1 << level));
  constexpr double kOffset = 1 << 22;  // keeps the cast non-negative for |coordinate| < 4e6 cells
  const int mask = m.cols - 1;
  const double fc = e * inv + kOffset;
  const double fr = n * inv + kOffset;
  const int ic = static_cast<int>(fc);
  const int ir = static_cast<int>(fr);
  if (ratio >= 0.5) return m.ptr<std::uint8_t>(ir & mask)[ic & mask];
  // Magnified (near the camera): bilinear, so texels do not show as blocks.
  const double wc = fc - ic;
  const double wr = fr - ir;
  const std::uint8_t* r0 = m.ptr<std::uint8_t>(ir & mask);
  const std::uint8_t* r1 = m.ptr<std::uint8_t>((ir + 1) & mask);
  const int c0 = ic & mask;
  const int c1 = (ic + 1) & mask;
  const double top = r0[c0] + wc * (r0[c1] - r0[c0]);
  const double bottom = r1[c0] + wc * (r1[c1] - r1[c0]);
  return static_cast<int>(top + wr * (bottom - top));
}

}  // namespace icewatch::sim
