// The per-frame shading of the renderer, split from renderer.cc to keep files small.
#pragma once

#include <cstdint>
#include <memory>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <vector>

#include <opencv2/core.hpp>

#include "sim/bev_raster.h"
#include "sim/camera_rays.h"
#include "sim/renderer.h"
#include "sim/scene_objects.h"
#include "sim/skyline.h"
#include "sim/textures.h"

namespace icewatch::sim {

// Everything that does not change from frame to frame of one scenario.
struct StaticScene {
  BevGrid grid;
  cv::Mat shore;  // BuildShoreRaster
  std::vector<GcpBoard> boards;
  std::vector<cv::Mat> marker_cells;
  std::vector<BoxObject> boxes;
  NoiseTexture land;
  NoiseTexture land_coarse;
  NoiseTexture ripple;
  std::vector<float> gauss;  // standard normal samples for sensor noise (65536 + 3 x widest)
};

StaticScene MakeStaticScene(const Scenario& scenario, const RenderOptions& options);

struct FrameContext {
  const Scenario* scenario = nullptr;
  const StaticScene* scene = nullptr;
  const cv::Mat* raster = nullptr;  // BuildSceneRaster of the epoch
  IceSurface surface = IceSurface::kGrey;
  Appearance appearance;
  double time_s = 0.0;  // seconds, for animation (ripples)
  // The camera's skyline (tree line, landmarks by azimuth); null when the appearance has no
  // tree line and no mirror reflection.
  const Skyline* skyline = nullptr;
};

// out[i] = in[i] rounded half up and saturated to 0..255: (int)(clamp(in + 0.5, 0, 255)), the
// same bytes as clamping the truncated integer. SSE2 (the x86-64 baseline) by hand: GCC's
// auto-vectorised clamps came out as masks and shuffles, slower than scalar.
inline void RoundToBytes(const float* __restrict in, int n, std::uint8_t* __restrict out) {
  int i = 0;
#if defined(__SSE2__)
  const __m128 half = _mm_set1_ps(0.5f), lo = _mm_setzero_ps(), hi = _mm_set1_ps(255.0f);
  for (; i + 16 <= n; i += 16) {
    __m128i q[4];
    for (int k = 0; k < 4; ++k) {
      const __m128 x = _mm_add_ps(_mm_loadu_ps(in + i + 4 * k), half);
      q[k] = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(x, lo), hi));
    }
    const __m128i w0 = _mm_packs_epi32(q[0], q[1]);
    const __m128i w1 = _mm_packs_epi32(q[2], q[3]);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm_packus_epi16(w0, w1));
  }
#endif
  for (; i < n; ++i) {
    float x = in[i] + 0.5f;
    x = x > 0.0f ? x : 0.0f;
    x = x < 255.0f ? x : 255.0f;
    out[i] = static_cast<std::uint8_t>(static_cast<int>(x));
  }
}

// Draws ground, water, ice and sky into image/mask (sized like the camera sensor).
void RenderGround(const FrameContext& ctx, const CameraRays& rays, cv::Mat* image, cv::Mat* mask);
// Draws the upright objects (landmark boxes, GCP posts and boards) over the ground.
void RenderObjects(const FrameContext& ctx, const CameraRays& rays, cv::Mat* image, cv::Mat* mask);

}  // namespace icewatch::sim
