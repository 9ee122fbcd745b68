// Bird's-eye classification rasters of the water plane: signed distance to the shoreline and to
// the ice edge, sampled per pixel by the renderer instead of testing polygons per pixel.
#pragma once

#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "sim/scenario.h"

namespace icewatch::sim {

// Signed distances are stored as uint8: value = 128 + round(sd * kBevUnitsPerM), clamped to
// [1, 255]; sd > 0 inside (reservoir or ice), so |sd| saturates at ~2.5 m.
inline constexpr double kBevUnitsPerM = 50.0;

struct BevGrid {
  Eigen::Vector2d origin_en = Eigen::Vector2d::Zero();  // corner of cell (0, 0)
  double cell_m = 0.1;
  int cols = 0;  // along east
  int rows = 0;  // along north
};

// The grid covering the reservoir plus a margin.
BevGrid MakeBevGrid(const Ring& reservoir, double cell_m, double margin_m = 4.0);

// Signed distance to the shoreline (inside the reservoir positive).
cv::Mat BuildShoreRaster(const BevGrid& grid, const Ring& reservoir);
// Signed distance to the ice edge (inside ice positive), ice clipped to the reservoir.
// Empty Mat if the epoch has no ice.
cv::Mat BuildIceRaster(const BevGrid& grid, const Ring& reservoir,
                       const std::vector<Polygon>& polygons);

// Shore (channel 0) and ice (channel 1) signed distances interleaved in one CV_8UC2 raster, so
// one cache line serves both lookups. No ice: channel 1 is all "far outside".
cv::Mat BuildSceneRaster(const cv::Mat& shore, const cv::Mat& ice);

// Bilinear signed distances in metres at (e, n) from a BuildSceneRaster raster; false outside
// the grid (land everywhere there).
inline bool SampleScene(const BevGrid& grid, const cv::Mat& raster, double e, double n,
                        double* shore_sd, double* ice_sd) {
  const double fx = (e - grid.origin_en.x()) / grid.cell_m - 0.5;
  const double fy = (n - grid.origin_en.y()) / grid.cell_m - 0.5;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < grid.cols - 1 && fy < grid.rows - 1)) return false;
  const int ix = static_cast<int>(fx);
  const int iy = static_cast<int>(fy);
  const float wx = static_cast<float>(fx - ix);
  const float wy = static_cast<float>(fy - iy);
  const std::uint8_t* r0 = raster.ptr<std::uint8_t>(iy) + 2 * ix;
  const std::uint8_t* r1 = r0 + raster.step[0];
  const float w00 = (1 - wx) * (1 - wy), w01 = wx * (1 - wy), w10 = (1 - wx) * wy, w11 = wx * wy;
  constexpr float kInv = static_cast<float>(1.0 / kBevUnitsPerM);
  *shore_sd = (w00 * r0[0] + w01 * r0[2] + w10 * r1[0] + w11 * r1[2] - 128.0f) * kInv;
  *ice_sd = (w00 * r0[1] + w01 * r0[3] + w10 * r1[1] + w11 * r1[3] - 128.0f) * kInv;
  return true;
}

// SampleScene with the grid constants hoisted (multiplications instead of divisions, the raster
// row stride in a register), for the renderer's per-pixel loop. The raster must outlive it.
class SceneSampler {
 public:
  SceneSampler(const BevGrid& grid, const cv::Mat& raster)
      : inv_cell_(1.0 / grid.cell_m),
        off_x_(grid.origin_en.x()),
        off_y_(grid.origin_en.y()),
        max_x_(grid.cols - 1),
        max_y_(grid.rows - 1),
        data_(raster.ptr<std::uint8_t>(0)),
        step_(raster.step[0]) {}

  // As SampleScene, but in raster units (128 + 50 x metres, bilinear); false outside the grid.
  bool SampleUnits(double e, double n, float* shore, float* ice) const {
    const double fx = (e - off_x_) * inv_cell_ - 0.5;
    const double fy = (n - off_y_) * inv_cell_ - 0.5;
    if (!(fx >= 0.0 && fy >= 0.0 && fx < max_x_ && fy < max_y_)) return false;
    const int ix = static_cast<int>(fx);
    const int iy = static_cast<int>(fy);
    const float wx = static_cast<float>(fx - ix);
    const float wy = static_cast<float>(fy - iy);
    const std::uint8_t* r0 = data_ + static_cast<std::size_t>(iy) * step_ + 2 * ix;
    const std::uint8_t* r1 = r0 + step_;
    const float w00 = (1 - wx) * (1 - wy), w01 = wx * (1 - wy), w10 = (1 - wx) * wy, w11 = wx * wy;
#if defined(__SSE2__)
    // Both channels at once, summed in the scalar order below (same floats, no FMA on SSE2).
    std::uint32_t top, bottom;
    std::memcpy(&top, r0, 4);
    std::memcpy(&bottom, r1, 4);
    const __m128i zero = _mm_setzero_si128();
    const auto lanes = [&](std::uint32_t bytes) {  // [shore0, ice0, shore1, ice1]
      const __m128i b8 = _mm_cvtsi32_si128(static_cast<int>(bytes));
      return _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(b8, zero), zero));
    };
    const __m128 pa = _mm_mul_ps(lanes(top), _mm_set_ps(w01, w01, w00, w00));
    const __m128 pb = _mm_mul_ps(lanes(bottom), _mm_set_ps(w11, w11, w10, w10));
    __m128 sum = _mm_add_ps(pa, _mm_movehl_ps(pa, pa));
    sum = _mm_add_ps(sum, pb);
    sum = _mm_add_ps(sum, _mm_movehl_ps(pb, pb));
    *shore = _mm_cvtss_f32(sum);
    *ice = _mm_cvtss_f32(_mm_shuffle_ps(sum, sum, 1));
#else
    *shore = w00 * r0[0] + w01 * r0[2] + w10 * r1[0] + w11 * r1[2];
    *ice = w00 * r0[1] + w01 * r0[3] + w10 * r1[1] + w11 * r1[3];
#endif
    return true;
  }

#if defined(__SSE2__)
  // SampleUnits for two points at once, the same operations in the same order (so the same
  // floats): lanes [shore0, ice0, shore1, ice1]. `inside` gets all-ones 64-bit lanes for points
  // inside the grid (their units lanes are meaningless otherwise).
  __m128 SampleUnitsPair(__m128d e, __m128d n, __m128d* inside) const {
    const __m128d half = _mm_set1_pd(0.5), inv = _mm_set1_pd(inv_cell_);
    __m128d fx = _mm_sub_pd(_mm_mul_pd(_mm_sub_pd(e, _mm_set1_pd(off_x_)), inv), half);
    __m128d fy = _mm_sub_pd(_mm_mul_pd(_mm_sub_pd(n, _mm_set1_pd(off_y_)), inv), half);
    const __m128d zero = _mm_setzero_pd();
    const __m128d in = _mm_and_pd(
        _mm_and_pd(_mm_cmpge_pd(fx, zero), _mm_cmpge_pd(fy, zero)),
        _mm_and_pd(_mm_cmplt_pd(fx, _mm_set1_pd(max_x_)), _mm_cmplt_pd(fy, _mm_set1_pd(max_y_))));
    *inside = in;
    fx = _mm_and_pd(fx, in);  // outside points read cell (0, 0) and are discarded
    fy = _mm_and_pd(fy, in);
    const __m128i ix = _mm_cvttpd_epi32(fx);
    const __m128i iy = _mm_cvttpd_epi32(fy);
    const __m128 wx = _mm_cvtpd_ps(_mm_sub_pd(fx, _mm_cvtepi32_pd(ix)));  // [wx0, wx1, 0, 0]
    const __m128 wy = _mm_cvtpd_ps(_mm_sub_pd(fy, _mm_cvtepi32_pd(iy)));
    const __m128 one = _mm_set1_ps(1.0f);
    const __m128 ox = _mm_sub_ps(one, wx), oy = _mm_sub_ps(one, wy);
    // Per point weights, each duplicated for the point's two channels: [w0, w0, w1, w1].
    const auto dup = [](__m128 w) { return _mm_unpacklo_ps(w, w); };
    const __m128 w00 = dup(_mm_mul_ps(ox, oy)), w01 = dup(_mm_mul_ps(wx, oy));
    const __m128 w10 = dup(_mm_mul_ps(ox, wy)), w11 = dup(_mm_mul_ps(wx, wy));
    const std::uint8_t* a0 =
        data_ + static_cast<std::size_t>(_mm_cvtsi128_si32(iy)) * step_ + 2 * _mm_cvtsi128_si32(ix);
    const std::uint8_t* b0 =
        data_ + static_cast<std::size_t>(_mm_cvtsi128_si32(_mm_shuffle_epi32(iy, 1))) * step_ +
        2 * _mm_cvtsi128_si32(_mm_shuffle_epi32(ix, 1));
    const auto row = [](const std::uint8_t* a, const std::uint8_t* b, __m128* c0, __m128* c1) {
      std::uint32_t ta, tb;
      std::memcpy(&ta, a, 4);
      std::memcpy(&tb, b, 4);
      const __m128i zero_i = _mm_setzero_si128();
      const __m128i b8 = _mm_unpacklo_epi32(_mm_cvtsi32_si128(static_cast<int>(ta)),
                                            _mm_cvtsi32_si128(static_cast<int>(tb)));
      const __m128i b16 = _mm_unpacklo_epi8(b8, zero_i);
      const __m128 la = _mm_cvtepi32_ps(_mm_unpacklo_epi16(b16, zero_i));  // a's 4 bytes
      const __m128 lb = _mm_cvtepi32_ps(_mm_unpackhi_epi16(b16, zero_i));  // b's 4 bytes
      *c0 = _mm_shuffle_ps(la, lb, _MM_SHUFFLE(1, 0, 1, 0));  // the left cells' two channels
      *c1 = _mm_shuffle_ps(la, lb, _MM_SHUFFLE(3, 2, 3, 2));  // the right cells'
    };
    __m128 t0, t1, b0v, b1v;
    row(a0, b0, &t0, &t1);
    row(a0 + step_, b0 + step_, &b0v, &b1v);
    __m128 sum = _mm_add_ps(_mm_mul_ps(t0, w00), _mm_mul_ps(t1, w01));
    sum = _mm_add_ps(sum, _mm_mul_ps(b0v, w10));
    return _mm_add_ps(sum, _mm_mul_ps(b1v, w11));
  }
#endif

 private:
  double inv_cell_, off_x_, off_y_, max_x_, max_y_;
  const std::uint8_t* data_;
  std::size_t step_;
};

// Bilinear signed distance in metres at (e, n); `outside` outside the grid.
inline double SampleSignedDistance(const BevGrid& grid, const cv::Mat& raster, double e, double n,
                                   double outside) {
  const double fx = (e - grid.origin_en.x()) / grid.cell_m - 0.5;
  const double fy = (n - grid.origin_en.y()) / grid.cell_m - 0.5;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < grid.cols - 1 && fy < grid.rows - 1)) return outside;
  const int ix = static_cast<int>(fx);
  const int iy = static_cast<int>(fy);
  const double wx = fx - ix;
  const double wy = fy - iy;
  const std::uint8_t* r0 = raster.ptr<std::uint8_t>(iy) + ix;
  const std::uint8_t* r1 = r0 + raster.step[0];
  const double top = r0[0] + wx * (r0[1] - r0[0]);
  const double bottom = r1[0] + wx * (r1[1] - r1[0]);
  return (top + wy * (bottom - top) - 128.0) * (1.0 / kBevUnitsPerM);
}

// Exact point-in-polygon (even-odd over all rings), for tests and one-off checks.
bool PointInRing(const Ring& ring, const Eigen::Vector2d& p);
bool PointInIce(const std::vector<Polygon>& polygons, const Eigen::Vector2d& p);

}  // namespace icewatch::sim
