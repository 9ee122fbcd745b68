// Tileable procedural noise textures with a mip pyramid (so distant ground does not sparkle).
#pragma once

#include <array>
#include <bit>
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

// SampleTexture with the per-level constants precomputed (no division, no level loop, no Mat
// lookups per sample): the same texel values, for the renderer's per-pixel loops. The texture
// must outlive the sampler.
class TextureSampler {
 public:
  TextureSampler() = default;
  explicit TextureSampler(const NoiseTexture& tex);

  int Sample(double e, double n, double footprint_m) const {
    // A product instead of SampleTexture's quotient: it can differ in the last bit, which
    // changes the level only for a ratio within 1e-16 of a power of two.
    const double ratio = footprint_m * inv_cell_m_;
    int level = 0;
    if (ratio > 1.0) {
      // The smallest k with ratio / 2^k <= 1, i.e. ceil(log2(ratio)), from the double's bits.
      const auto bits = std::bit_cast<std::uint64_t>(ratio);
      const int exponent = static_cast<int>(bits >> 52) - 1023;
      level = exponent + ((bits & ((std::uint64_t{1} << 52) - 1)) != 0 ? 1 : 0);
      if (level > last_) level = last_;
    }
    const Level& lv = levels_[level];
    constexpr double kOffset = 1 << 22;  // as SampleTexture
    const double fc = e * lv.inv + kOffset;
    const double fr = n * lv.inv + kOffset;
    const int ic = static_cast<int>(fc);
    const int ir = static_cast<int>(fr);
    const int mask = lv.mask;
    if (ratio >= 0.5) return lv.data[((ir & mask) << lv.shift) + (ic & mask)];
    const double wc = fc - ic;
    const double wr = fr - ir;
    const std::uint8_t* r0 = lv.data + ((ir & mask) << lv.shift);
    const std::uint8_t* r1 = lv.data + (((ir + 1) & mask) << lv.shift);
    const int c0 = ic & mask;
    const int c1 = (ic + 1) & mask;
    const double top = r0[c0] + wc * (r0[c1] - r0[c0]);
    const double bottom = r1[c0] + wc * (r1[c1] - r1[c0]);
    return static_cast<int>(top + wr * (bottom - top));
  }

 private:
  struct Level {
    const std::uint8_t* data = nullptr;  // continuous, (1 << shift) square
    int mask = 0;
    int shift = 0;
    double inv = 0.0;  // texels per metre
  };
  std::array<Level, 24> levels_{};
  int last_ = 0;
  double inv_cell_m_ = 1.0;
};

}  // namespace icewatch::sim
