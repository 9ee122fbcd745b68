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
