#include "sim/render_scene.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "sim/shading.h"

namespace icewatch::sim {
namespace {

constexpr double kMaxDistanceM = 50000.0;

// The per-frame lookups of ShadeGround with their constants hoisted out of the pixel loop.
struct GroundSamplers {
  SceneSampler scene;
  TextureSampler land;
  TextureSampler land_coarse;
  TextureSampler ripple;
};

// Classification of one ground pixel from the scene raster: land (shore_sd <= 0), ice
// (ice_sd > 0) or water; outside the raster land, both distances -10 m.
inline std::uint8_t Classify(const SceneSampler& scene, double e, double n, float* shore_sd,
                             float* ice_sd) {
  float shore_units, ice_units;
  *shore_sd = -10.0f;
  *ice_sd = -10.0f;
  if (scene.SampleUnits(e, n, &shore_units, &ice_units)) {
    constexpr float kInv = static_cast<float>(1.0 / kBevUnitsPerM);
    *shore_sd = (shore_units - 128.0f) * kInv;
    *ice_sd = (ice_units - 128.0f) * kInv;
  }
  // Without branches (the raster values decide, and they mispredicted at every edge).
  const int water_side = *shore_sd > 0.0f ? 1 : 0;
  const int ice = *ice_sd > 0.0f ? 1 : 0;
  return static_cast<std::uint8_t>(kMaskLand + water_side * (1 + ice));
}

// FogTransmission over a row; two pixels at a time in SSE2 doubles (the same products).
void FogRow(const Shading& sh, const float* __restrict dist, int w, float* __restrict fog) {
  int u = 0;
#if defined(__SSE2__)
  const __m128d k = _mm_set1_pd(sh.fog_k), scale = _mm_set1_pd(sh.fog_lut_scale);
  const __m128d end = _mm_set1_pd(1024.0);
  for (; u + 2 <= w; u += 2) {
    const __m128d d =
        _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(dist + u))));
    __m128d f = _mm_mul_pd(_mm_mul_pd(k, d), scale);
    const __m128d beyond = _mm_cmpge_pd(f, end);
    f = _mm_andnot_pd(beyond, f);  // index 0, overwritten below
    const __m128i i = _mm_cvttpd_epi32(f);
    const int bits = _mm_movemask_pd(beyond);
    fog[u] = (bits & 1) ? 0.0f : sh.fog_lut[_mm_cvtsi128_si32(i)];
    fog[u + 1] = (bits & 2) ? 0.0f : sh.fog_lut[_mm_cvtsi128_si32(_mm_shuffle_epi32(i, 1))];
  }
#endif
  for (; u < w; ++u) fog[u] = FogTransmission(sh, dist[u]);
}

// CameraRays::Undistorted over a row (y fixed), with the table hoisted; two pixels at a time
// in SSE2 doubles, the same operations in the same order as the scalar tail.
void UndistortRow(const double* __restrict xd, double y, const double* __restrict lut,
                  double lut_last, double lut_scale, int w, float* __restrict xu,
                  float* __restrict yu) {
  const double y2 = y * y;
  int u = 0;
#if defined(__SSE2__)
  const __m128d y2v = _mm_set1_pd(y2), yv = _mm_set1_pd(y), scale = _mm_set1_pd(lut_scale);
  const __m128d last = _mm_set1_pd(lut_last), clamped = _mm_set1_pd(lut_last - 1e-9);
  for (; u + 2 <= w; u += 2) {
    const __m128d x = _mm_loadu_pd(xd + u);
    __m128d f = _mm_mul_pd(_mm_add_pd(_mm_mul_pd(x, x), y2v), scale);
    const __m128d over = _mm_cmpge_pd(f, last);
    f = _mm_or_pd(_mm_and_pd(over, clamped), _mm_andnot_pd(over, f));
    const __m128i i = _mm_cvttpd_epi32(f);
    const __m128d wt = _mm_sub_pd(f, _mm_cvtepi32_pd(i));
    const int i0 = _mm_cvtsi128_si32(i), i1 = _mm_cvtsi128_si32(_mm_shuffle_epi32(i, 1));
    const __m128d lo = _mm_set_pd(lut[i1], lut[i0]);
    const __m128d hi = _mm_set_pd(lut[i1 + 1], lut[i0 + 1]);
    const __m128d sc = _mm_add_pd(lo, _mm_mul_pd(wt, _mm_sub_pd(hi, lo)));
    _mm_storel_pi(reinterpret_cast<__m64*>(xu + u), _mm_cvtpd_ps(_mm_mul_pd(x, sc)));
    _mm_storel_pi(reinterpret_cast<__m64*>(yu + u), _mm_cvtpd_ps(_mm_mul_pd(yv, sc)));
  }
#endif
  for (; u < w; ++u) {
    const double x = xd[u];
    double f = (x * x + y2) * lut_scale;
    if (f >= lut_last) f = lut_last - 1e-9;
    const int i = static_cast<int>(f);
    const double wt = f - i;
    const double sc = lut[i] + wt * (lut[i + 1] - lut[i]);
    xu[u] = static_cast<float>(x * sc);
    yu[u] = static_cast<float>(y * sc);
  }
}

// Classify over a row; sky where the ray does not reach the water plane. Two pixels at a time
// in SSE2 (the same floats as Classify); sky pixels get distances too, which nobody reads.
void ClassifyRow(const SceneSampler& scene, const float* __restrict pe, const float* __restrict pn,
                 const float* __restrict uz, bool above, int w, std::uint8_t* __restrict cls,
                 float* __restrict shore_sd, float* __restrict ice_sd) {
  int u = 0;
#if defined(__SSE2__)
  const __m128 k128 = _mm_set1_ps(128.0f), outside = _mm_set1_ps(-10.0f), zero = _mm_setzero_ps();
  const __m128 inv = _mm_set1_ps(static_cast<float>(1.0 / kBevUnitsPerM));
  for (; u + 2 <= w; u += 2) {
    const __m128d e =
        _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pe + u))));
    const __m128d n =
        _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pn + u))));
    __m128d inside_pd;
    const __m128 units = scene.SampleUnitsPair(e, n, &inside_pd);
    const __m128 inside = _mm_castpd_ps(inside_pd);  // [in0, in0, in1, in1]
    const __m128 sd = _mm_or_ps(_mm_and_ps(inside, _mm_mul_ps(_mm_sub_ps(units, k128), inv)),
                                _mm_andnot_ps(inside, outside));
    _mm_storel_pi(reinterpret_cast<__m64*>(shore_sd + u),
                  _mm_shuffle_ps(sd, sd, _MM_SHUFFLE(2, 0, 2, 0)));
    _mm_storel_pi(reinterpret_cast<__m64*>(ice_sd + u),
                  _mm_shuffle_ps(sd, sd, _MM_SHUFFLE(3, 1, 3, 1)));
    const int positive = _mm_movemask_ps(_mm_cmpgt_ps(sd, zero));  // shore0 ice0 shore1 ice1
    for (int k = 0; k < 2; ++k) {
      const int water_side = (positive >> (2 * k)) & 1;
      const int ice = (positive >> (2 * k + 1)) & 1;
      const bool sky = uz[u + k] >= 0.0f || !above;
      cls[u + k] = sky ? static_cast<std::uint8_t>(kMaskSky)
                       : static_cast<std::uint8_t>(kMaskLand + water_side * (1 + ice));
    }
  }
#endif
  for (; u < w; ++u) {
    if (uz[u] >= 0.0f || !above) {
      cls[u] = kMaskSky;
    } else {
      cls[u] = Classify(scene, pe[u], pn[u], &shore_sd[u], &ice_sd[u]);
    }
  }
}

// The texels a ground pixel of class cls needs: land: coarse (a) and detail (b); water: the
// ripple (a); ice: the ripple (a, clear ice only) and the detail at 1.3x (b).
inline void SampleGroundTextures(const GroundSamplers& smp, double time_s, IceSurface surface,
                                 std::uint8_t cls, double e, double n, double footprint, int* tex_a,
                                 int* tex_b) {
  switch (cls) {
    case kMaskLand:
      *tex_a = smp.land_coarse.Sample(e, n, footprint);
      *tex_b = smp.land.Sample(e, n, footprint);
      break;
    case kMaskIce:
      *tex_a = surface == IceSurface::kClear
                   ? smp.ripple.Sample(e + 0.35 * time_s, n + 0.12 * time_s, footprint)
                   : 128;
      *tex_b = smp.land.Sample(e * 1.3, n * 1.3, footprint);
      break;
    default:
      *tex_a = smp.ripple.Sample(e + 0.35 * time_s, n + 0.12 * time_s, footprint);
      *tex_b = 0;
      break;
  }
}

// The sky reflection terms of water (and clear ice) for a run of pixels: Schlick's Fresnel term
// with the ripples tilting the facets, and the sky LUT index of the reflected elevation. Two
// pixels at a time in SSE2 doubles, the same operations in the same order as the scalar tail.
void WaterTerms(const int* __restrict tex_a, const float* __restrict uz, int n, float ripple_scale,
                float* __restrict fresnel, int* __restrict sky_index) {
  int u = 0;
#if defined(__SSE2__)
  const __m128d lo = _mm_set1_pd(0.005), hi = _mm_set1_pd(1.0), one = _mm_set1_pd(1.0);
  const __m128d k06 = _mm_set1_pd(0.6), k098 = _mm_set1_pd(0.98), k002 = _mm_set1_pd(0.02);
  const __m128d k256 = _mm_set1_pd(256.0);
  for (; u + 2 <= n; u += 2) {
    // ripple = (tex - 128) / 128 is exact in float and in double.
    const __m128i t = _mm_set_epi32(0, 0, tex_a[u + 1] - 128, tex_a[u] - 128);
    const __m128d ripple = _mm_mul_pd(_mm_mul_pd(_mm_cvtepi32_pd(t), _mm_set1_pd(1.0 / 128.0)),
                                      _mm_set1_pd(static_cast<double>(ripple_scale)));
    const __m128d grazing =
        _mm_set_pd(-static_cast<double>(uz[u + 1]), -static_cast<double>(uz[u]));
    __m128d g = _mm_mul_pd(grazing, _mm_add_pd(one, _mm_mul_pd(k06, ripple)));
    g = _mm_min_pd(_mm_max_pd(g, lo), hi);
    const __m128d m = _mm_sub_pd(one, g);
    const __m128d m2 = _mm_mul_pd(m, m);
    const __m128d f = _mm_add_pd(k002, _mm_mul_pd(_mm_mul_pd(_mm_mul_pd(k098, m2), m2), m));
    const __m128 f32 = _mm_cvtpd_ps(f);
    fresnel[u] = _mm_cvtss_f32(f32);
    fresnel[u + 1] = _mm_cvtss_f32(_mm_shuffle_ps(f32, f32, 1));
    const __m128i idx = _mm_cvttpd_epi32(_mm_mul_pd(g, k256));
    sky_index[u] = _mm_cvtsi128_si32(idx);
    sky_index[u + 1] = _mm_cvtsi128_si32(_mm_shuffle_epi32(idx, 1));
  }
#endif
  for (; u < n; ++u) {
    const float ripple = (tex_a[u] - 128) * (1.0f / 128.0f) * ripple_scale;
    const double grazing = -uz[u];
    const double g = std::clamp(grazing * (1.0 + 0.6 * ripple), 0.005, 1.0);
    const double m = 1.0 - g;
    const double m2 = m * m;
    fresnel[u] = static_cast<float>(0.02 + 0.98 * m2 * m2 * m);
    sky_index[u] = static_cast<int>(g * 256.0);  // g in [0.005, 1]: no clamp needed
  }
}

// The colour of a ground pixel (before fog) from its class, distances and texels.
Bgr ShadeGround(const Shading& sh, IceSurface surface, std::uint8_t cls, double shore_sd,
                double ice_sd, int tex_a, int tex_b, float fresnel, const Bgr& sky, float dir_x,
                float dir_y, float dir_z) {
  if (cls == kMaskLand) {
    const float coarse = tex_a * (1.0f / 255.0f);
    const float detail = tex_b * (1.0f / 128.0f);
    Bgr c = Mix(kSoil, kGrass, std::clamp(coarse * 1.6f - 0.3f, 0.0f, 1.0f));
    if (shore_sd > -2.5) c = Mix(kGravel, c, static_cast<float>(-shore_sd / 2.5));
    if (sh.land_snow <= 0.0f) return c * (sh.light * (0.7f + 0.3f * detail));
    // Snow lies in patches where the coarse noise is low: a share of about land_snow of the
    // ground (all of it at 1), with a soft edge; grass tufts and ruts show through a little.
    const float cover =
        std::clamp((1.4f * sh.land_snow - 0.2f - coarse) * 12.5f + 0.5f, 0.0f, 1.0f);
    return Mix(c * (0.7f + 0.3f * detail), sh.snow * (0.93f + 0.07f * detail), cover) * sh.light;
  }
  const float ripple = (tex_a - 128) * (1.0f / 128.0f) * sh.ripple_scale;
  if (cls == kMaskIce) {
    Bgr ice;
    const float detail = tex_b * (1.0f / 128.0f) - 1.0f;
    switch (surface) {
      case IceSurface::kClear:
        ice = Mix(sh.clear_lit, sky, 0.6f * fresnel) + Bgr{3, 3, 3} * detail;
        break;
      case IceSurface::kGrey:
        ice = sh.grey_ice * (sh.light * (1.0f + 0.07f * detail));
        break;
      case IceSurface::kSnow:
        ice = sh.snow * (sh.light * (1.0f + 0.05f * detail));
        break;
    }
    if (sh.wet > 0.0f) {
      // Wet ice and snow: darker, towards slush, with a film that reflects the sky.
      ice = Mix(ice, sh.slush_lit * 0.85f, 0.55f * sh.wet);
      if (surface != IceSurface::kClear) ice = Mix(ice, sky, 0.6f * sh.wet * fresnel);
    }
    // The slush band: wet grey at the edge, fading into the ice over 1.5 m.
    if (ice_sd < 1.5) {
      const float w = static_cast<float>(ice_sd / 1.5);
      ice = Mix(sh.slush_lit, ice, w * w * (3.0f - 2.0f * w));
    }
    return ice;
  }
  Bgr water = Mix(sh.water_lit, sky, fresnel);
  if (sh.glare) {
    // The reflected ray (z mirrored) against the sun.
    const double c = static_cast<double>(dir_x) * sh.sun.x() +
                     static_cast<double>(dir_y) * sh.sun.y() -
                     static_cast<double>(dir_z) * sh.sun.z() + 0.015 * ripple;
    if (c > 0.96) {
      const double q = (c - 0.96) / 0.04;
      const float add = static_cast<float>(255.0 * q * q * q);
      water = water + Bgr{add, add, add};
    }
  }
  if (ice_sd > -0.3)
    water = Mix(water, sh.slush_lit, static_cast<float>(0.6 * (1.0 + ice_sd / 0.3)));
  return water;
}

struct RowGeometryParams {
  float f[3], r[3], d[3];
  float height, inv_f, ce, cn, max_dist;
};

// Ray geometry for one row from undistorted coordinates: unit direction, the distance to the
// water plane along it (clamped), the plane point and the pixel footprint. Branch-free so the
// compiler vectorises it.
void RowGeometry(const RowGeometryParams& p, int w, const float* __restrict xu,
                 const float* __restrict yu, float* __restrict ux, float* __restrict uy,
                 float* __restrict uz, float* __restrict pe, float* __restrict pn,
                 float* __restrict dist, float* __restrict foot) {
  const float fx = p.f[0], fy = p.f[1], fz = p.f[2];
  const float rx = p.r[0], ry = p.r[1], rz = p.r[2];
  const float dx0 = p.d[0], dy0 = p.d[1], dz0 = p.d[2];
  const float height = p.height, inv_f = p.inv_f, ce = p.ce, cn = p.cn, max_dist = p.max_dist;
  for (int u = 0; u < w; ++u) {
    const float dx = fx + xu[u] * rx + yu[u] * dx0;
    const float dy = fy + xu[u] * ry + yu[u] * dy0;
    const float dz = fz + xu[u] * rz + yu[u] * dz0;
    const float inv_len = 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz);
    const float x = dx * inv_len, y = dy * inv_len, z = dz * inv_len;
    ux[u] = x;
    uy[u] = y;
    uz[u] = z;
    const float grazing = std::max(-z, 1e-6f);
    const float d = std::min(-height / grazing, max_dist);
    dist[u] = d;
    pe[u] = ce + d * x;
    pn[u] = cn + d * y;
    foot[u] = d * inv_f / std::sqrt(std::max(grazing, 0.01f));
  }
}

// Per-frame tan(elevation) thresholds of the skyline: the tree tops seen from the camera and,
// for the mirror image, tree and landmark tops seen from the mirror camera (h below the plane).
struct SkylineFrame {
  const Skyline* sky = nullptr;
  bool trees = false;   // draw the tree line in the direct view
  bool mirror = false;  // mirror image on water and clear or wet ice
  float height_m = 0.0f;  // camera above the water plane
  std::vector<float> tree_top_tan, tree_mirror_tan, box_mirror_tan;
  // Bounds for a per-pixel early out: the highest tree top (tan, from the camera), the highest
  // mirrored object (tan, from the mirror camera) and the nearest tree wall (m).
  float max_top_tan = -1e9f, max_mirror_tan = -1e9f, min_tree_dist_m = 1e9f;
};

// Which skyline bins the frame can see: the bins of the image border's rays, as a set of bin
// flags (the shortest arc covering them, a few bins of margin); every bin when the view holds
// the nadir or the zenith (then every azimuth is inside the border).
std::vector<std::uint8_t> VisibleBins(const CameraRays& rays) {
  std::vector<float> az;
  const auto add = [&](int u, int v) {
    double xu, yu;
    rays.Undistorted(u, v, &xu, &yu);
    const Eigen::Vector3d d = rays.Ray(xu, yu);
    az.push_back(PseudoAzimuth(static_cast<float>(d.x()), static_cast<float>(d.y())));
  };
  for (int u = 0; u < rays.width; u += 8) {
    add(u, 0);
    add(u, rays.height - 1);
  }
  for (int v = 0; v < rays.height; v += 8) {
    add(0, v);
    add(rays.width - 1, v);
  }
  add(rays.width - 1, rays.height - 1);
  std::vector<std::uint8_t> visible(kSkylineBins, 1);
  const double half_diag = std::atan(std::hypot(rays.xd.front(), rays.yd.front()) * 1.5);
  const double up = std::asin(std::clamp(rays.forward.z(), -1.0, 1.0));
  if (std::abs(up) + half_diag >= 0.5 * std::numbers::pi) return visible;
  std::sort(az.begin(), az.end());
  // The largest gap between neighbours (circularly) is the part of the circle not seen.
  float gap = az.front() + 4.0f - az.back(), gap_start = az.back();
  for (std::size_t i = 1; i < az.size(); ++i) {
    if (az[i] - az[i - 1] > gap) {
      gap = az[i] - az[i - 1];
      gap_start = az[i - 1];
    }
  }
  constexpr float kPerUnit = kSkylineBins / 4.0f;
  constexpr int kMargin = 8;
  const int first = static_cast<int>((gap_start + gap) * kPerUnit) - kMargin;
  const int last = static_cast<int>(gap_start * kPerUnit) + kMargin;
  const int span = ((last - first) % kSkylineBins + kSkylineBins) % kSkylineBins;
  std::fill(visible.begin(), visible.end(), 0);
  for (int k = 0; k <= span; ++k) visible[((first + k) % kSkylineBins + kSkylineBins) % kSkylineBins] = 1;
  return visible;
}

SkylineFrame MakeSkylineFrame(const Shading& sh, const Skyline* sky, float height_m,
                              const CameraRays& rays) {
  SkylineFrame f;
  if (!sky) return f;
  f.sky = sky;
  f.height_m = height_m;
  f.trees = sh.treeline_m > 0.0f;
  f.mirror = sh.reflection > 0.0f;
  f.tree_top_tan.resize(kSkylineBins);
  f.tree_mirror_tan.resize(kSkylineBins);
  f.box_mirror_tan.resize(kSkylineBins);
  const std::vector<std::uint8_t> visible = VisibleBins(rays);
  for (int b = 0; b < kSkylineBins; ++b) {
    const float top = sh.treeline_m * sky->tree_scale[b];
    const float d = sky->tree_dist_m[b];
    f.tree_top_tan[b] = f.trees && d < kNoObject ? (top - height_m) / d : -1e9f;
    f.tree_mirror_tan[b] = f.trees && d < kNoObject ? (top + height_m) / d : -1e9f;
    const float bd = sky->box_dist_m[b];
    f.box_mirror_tan[b] = bd < kNoObject ? (sky->box_top_m[b] + height_m) / bd : -1e9f;
    if (!visible[b]) continue;  // the bounds only serve pixels of this view
    if (f.trees) {
      f.max_top_tan = std::max(f.max_top_tan, f.tree_top_tan[b]);
      f.min_tree_dist_m = std::min(f.min_tree_dist_m, d);
    }
    if (f.mirror) {
      f.max_mirror_tan =
          std::max({f.max_mirror_tan, f.tree_mirror_tan[b], f.box_mirror_tan[b]});
    }
  }
  return f;
}

inline Bgr TreeColour(const Shading& sh, const Skyline& sky, int bin) {
  return Mix(kConifer, kBareTrees, sky.tree_tint[bin]) * sh.light;
}

// The skyline's share of a row: tree pixels in the direct view (cls becomes land, colour in
// special[u], flag 1) and the mirrored tree or landmark colour for water and mirroring ice
// (special[u], flag 2). Ripples tilt the water's facets and smear the mirror image vertically.
void SkylineRow(const Shading& sh, const SkylineFrame& sf, const TextureSampler& land,
                IceSurface surface, float inv_f, int w, const float* __restrict ux,
                const float* __restrict uy, const float* __restrict uz,
                const float* __restrict dist, const int* __restrict tex_a, std::uint8_t* cls,
                std::uint8_t* flag, Bgr* special) {
  const Skyline& sky = *sf.sky;
  const bool ice_mirrors = surface == IceSurface::kClear || sh.wet > 0.0f;
  // |tan(elevation)| >= |uz| and the horizontal distance <= dist: pixels whose ray is above every
  // tree top, or whose ground point is nearer than every tree wall and whose reflected ray
  // (ripple tilt included) is above every mirrored object, need nothing.
  const float mirror_limit = sf.mirror ? sf.max_mirror_tan + 0.012f * sh.ripple_scale : -1e9f;
  for (int u = 0; u < w; ++u) {
    flag[u] = 0;
    if (uz[u] >= 0.0f ? uz[u] >= sf.max_top_tan
                      : dist[u] < sf.min_tree_dist_m && -uz[u] > mirror_limit) {
      continue;
    }
    const float hl = std::max(std::sqrt(ux[u] * ux[u] + uy[u] * uy[u]), 1e-6f);
    const float tan_el = uz[u] / hl;
    // The nearest bin for distances and colours; tree tops interpolated between bins (no
    // staircase on the crowns' flanks when zoomed in).
    const float pos = PseudoAzimuth(ux[u], uy[u]) * (kSkylineBins / 4.0f) - 0.5f;
    const int b0 = static_cast<int>(pos + 1.0f) - 1;  // floor for pos >= -1
    const float frac = pos - static_cast<float>(b0);
    const int lo = b0 < 0 ? kSkylineBins - 1 : b0;
    const int hi = b0 + 1 >= kSkylineBins ? 0 : b0 + 1;
    const int b = frac < 0.5f ? lo : hi;
    const float tree_d = sky.tree_dist_m[b];
    const float tree_top = sf.tree_top_tan[lo] + frac * (sf.tree_top_tan[hi] - sf.tree_top_tan[lo]);
    if (sf.trees && tan_el < tree_top &&
        (cls[u] == kMaskSky || dist[u] * hl > tree_d)) {
      const float z = tree_d * tan_el + sf.height_m;  // height on the tree wall
      const float along = tree_d / hl;
      const int tex = land.Sample(b * 0.15, z * 0.8, along * inv_f);
      const float shade = (0.5f + 0.5f * tex * (1.0f / 128.0f)) *
                          (0.75f + 0.25f * std::min(1.0f, z / std::max(1.0f, sh.treeline_m)));
      special[u] = Mix(sh.horizon, TreeColour(sh, sky, b) * shade, FogTransmission(sh, along));
      flag[u] = 1;
      cls[u] = kMaskLand;
      continue;
    }
    if (!sf.mirror) continue;
    const bool water = cls[u] == kMaskWater;
    if (!water && !(cls[u] == kMaskIce && ice_mirrors)) continue;
    const float d_water = dist[u] * hl;  // horizontal distance to the reflecting point
    float tan_r = -tan_el;
    if (water) tan_r += 0.012f * sh.ripple_scale * (tex_a[u] - 128) * (1.0f / 128.0f);
    const float box_d = sky.box_dist_m[b];
    if (box_d > d_water && tan_r < sf.box_mirror_tan[b]) {
      const auto& c = sky.box_bgr[b];
      special[u] = Mix(sh.horizon, Bgr{c[0], c[1], c[2]} * (0.8f * sh.light),
                       FogTransmission(sh, (box_d - d_water) / hl));
      flag[u] = 2;
    } else if (tree_d > d_water &&
               tan_r < sf.tree_mirror_tan[lo] +
                           frac * (sf.tree_mirror_tan[hi] - sf.tree_mirror_tan[lo])) {
      special[u] = Mix(sh.horizon, TreeColour(sh, sky, b) * 0.9f,
                       FogTransmission(sh, (tree_d - d_water) / hl));
      flag[u] = 2;
    }
  }
}

}  // namespace

void RenderGround(const FrameContext& ctx, const CameraRays& rays, cv::Mat* image, cv::Mat* mask) {
  const Shading sh = MakeShading(ctx.appearance);
  const float height = static_cast<float>(ctx.surface_up_m - rays.centre_enu.z());
  const float inv_f = static_cast<float>(1.0 / rays.k.f_px);
  const float ce = static_cast<float>(rays.centre_enu.x());
  const float cn = static_cast<float>(rays.centre_enu.y());
  RowGeometryParams g;
  for (int i = 0; i < 3; ++i) {
    g.f[i] = static_cast<float>(rays.forward[i]);
    g.r[i] = static_cast<float>(rays.right[i]);
    g.d[i] = static_cast<float>(rays.down[i]);
  }
  g.height = height;
  g.inv_f = inv_f;
  g.ce = ce;
  g.cn = cn;
  g.max_dist = static_cast<float>(kMaxDistanceM);
  const int w = rays.width;
  // Structure of arrays per row: the geometry pass below has no branches or lookups, so the
  // compiler vectorises it (sqrt and divisions dominate otherwise).
  std::vector<float> buf(static_cast<std::size_t>(w) * 16);
  float* xu = buf.data();
  float* yu = xu + w;
  float* ux = yu + w;
  float* uy = ux + w;
  float* uz = uy + w;
  float* pe = uz + w;
  float* pn = pe + w;
  float* dist = pn + w;
  float* foot = dist + w;
  float* colour = foot + w;  // interleaved BGR of the row, before rounding
  float* shore_sd = colour + 3 * static_cast<std::ptrdiff_t>(w);
  float* ice_sd = shore_sd + w;
  float* fresnel = ice_sd + w;
  float* fog = fresnel + w;
  std::vector<int> tex_buf(3 * static_cast<std::size_t>(w));
  int* tex_a = tex_buf.data();
  int* tex_b = tex_a + w;
  int* sky_index = tex_b + w;
  std::vector<std::uint8_t> cls_buf(static_cast<std::size_t>(w));
  std::uint8_t* cls = cls_buf.data();
  const bool above = height < 0.0f;
  const SkylineFrame sf = MakeSkylineFrame(sh, ctx.skyline, -height, rays);
  const bool skyline = sf.trees || sf.mirror;
  std::vector<std::uint8_t> flag_buf(skyline ? static_cast<std::size_t>(w) : 0);
  std::vector<Bgr> special_buf(skyline ? static_cast<std::size_t>(w) : 0);
  std::uint8_t* flag = flag_buf.data();
  Bgr* special = special_buf.data();
  const GroundSamplers smp{SceneSampler(ctx.scene->grid, *ctx.raster),
                           TextureSampler(ctx.scene->land), TextureSampler(ctx.scene->land_coarse),
                           TextureSampler(ctx.scene->ripple)};
  const double* lut = rays.undistort_scale.data();
  const double lut_last = static_cast<double>(rays.undistort_scale.size()) - 1.0;
  const double lut_scale = rays.lut_scale_;
  const double* xd = rays.xd.data();
  for (int v = 0; v < rays.height; ++v) {
    UndistortRow(xd, rays.yd[v], lut, lut_last, lut_scale, w, xu, yu);
    RowGeometry(g, w, xu, yu, ux, uy, uz, pe, pn, dist, foot);
    // Short passes over the row instead of one long body per pixel: the texel loads of many
    // pixels are then in flight at once (the fused loop was bound by one pixel's latency chain).
    ClassifyRow(smp.scene, pe, pn, uz, above, w, cls, shore_sd, ice_sd);
    for (int u = 0; u < w; ++u) {
      if (cls[u] == kMaskSky) continue;
      SampleGroundTextures(smp, ctx.time_s, ctx.surface, cls[u], pe[u], pn[u], foot[u], &tex_a[u],
                           &tex_b[u]);
    }
    WaterTerms(tex_a, uz, w, sh.ripple_scale, fresnel, sky_index);
    FogRow(sh, dist, w, fog);
    if (skyline) {
      SkylineRow(sh, sf, smp.land, ctx.surface, inv_f, w, ux, uy, uz, dist, tex_a, cls, flag,
                 special);
    }
    float* px = colour;
    for (int u = 0; u < w; ++u, px += 3) {
      Bgr c;
      if (skyline && flag[u] == 1) {
        c = special[u];  // the tree line
      } else if (cls[u] == kMaskSky) {
        c = SkyColour(sh, uz[u], Eigen::Vector3d(ux[u], uy[u], uz[u]));
      } else {
        Bgr reflected = sh.sky_lut[sky_index[u]];
        if (skyline && flag[u] == 2) reflected = Mix(reflected, special[u], sh.reflection);
        const Bgr ground = ShadeGround(sh, ctx.surface, cls[u], shore_sd[u], ice_sd[u], tex_a[u],
                                       tex_b[u], fresnel[u], reflected, ux[u], uy[u], uz[u]);
        c = Mix(sh.horizon, ground, fog[u]);
      }
      px[0] = c.b;
      px[1] = c.g;
      px[2] = c.r;
    }
    if (mask) std::copy(cls, cls + w, mask->ptr<std::uint8_t>(v));
    RoundToBytes(colour, 3 * w, image->ptr<std::uint8_t>(v));
  }
}

StaticScene MakeStaticScene(const Scenario& scenario, const RenderOptions& options) {
  StaticScene sc;
  // Land and water meet at the true waterline, not at the surveyed shoreline.
  sc.grid = MakeBevGrid(scenario.TrueWaterline(), options.bev_cell_m);
  // Shore and ice share one interleaved raster per epoch (BuildSceneRaster).
  sc.shore = BuildShoreRaster(sc.grid, scenario.TrueWaterline());
  sc.boards = MakeGcpBoards(scenario);
  for (const auto& b : sc.boards) sc.marker_cells.push_back(MarkerCells(b.marker_id));
  sc.boxes = MakeBoxes(scenario, sc.boards);
  sc.land = MakeNoiseTexture(512, 0.2, 0x1a2b3c, {1.0, 3.0, 9.0});
  sc.land_coarse = MakeNoiseTexture(256, 2.0, 0x4d5e6f, {4.0, 12.0});
  sc.ripple = MakeNoiseTexture(256, 0.05, 0x7f8091, {1.5, 4.0});
  cv::RNG rng(0x5eed);
  int widest = 0;
  for (const auto& c : scenario.cameras) widest = std::max(widest, c.sensor.width);
  sc.gauss.resize((1 << 16) + 3 * static_cast<std::size_t>(widest));  // AddSensorNoise's span
  for (float& g : sc.gauss) g = static_cast<float>(rng.gaussian(1.0));
  return sc;
}

}  // namespace icewatch::sim
