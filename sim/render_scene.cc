#include "sim/render_scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace icewatch::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kMaxDistanceM = 50000.0;

struct Bgr {
  float b = 0, g = 0, r = 0;
  Bgr operator*(float s) const { return {b * s, g * s, r * s}; }
  Bgr operator+(const Bgr& o) const { return {b + o.b, g + o.g, r + o.r}; }
};
Bgr Mix(const Bgr& a, const Bgr& b, float w) { return a * (1.0f - w) + b * w; }

const Bgr kHorizon{200, 196, 192};
const Bgr kZenith{190, 138, 92};
const Bgr kWater{78, 66, 48};
const Bgr kSlush{112, 112, 106};
const Bgr kClearIce{66, 62, 56};
const Bgr kGreyIce{152, 152, 148};
const Bgr kSnow{238, 238, 234};
const Bgr kSoil{62, 84, 104};
const Bgr kGrass{70, 106, 92};
const Bgr kGravel{120, 126, 130};

// Per-frame constants for shading.
struct Shading {
  Eigen::Vector3d sun = Eigen::Vector3d::UnitZ();
  float light = 1.0f;  // diffuse illumination factor
  bool glare = false;
  double fog_k = 0.0;  // 3 / visibility: 5% contrast left at the visibility distance
  std::array<float, 1025> fog_lut{};
  double fog_lut_scale = 0.0;  // entries per unit of fog_k * distance
  float sun_glow = 0.0f;
  std::array<Bgr, 257> sky_lut{};       // sky colour by elevation sine 0..1
  Bgr water_lit, slush_lit, clear_lit;  // the base colours times light, once per frame
};

Shading MakeShading(const Appearance& a) {
  Shading s;
  const double az = a.sun_azimuth_deg * kDegToRad;
  const double el = a.sun_elevation_deg * kDegToRad;
  s.sun = Eigen::Vector3d(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
  s.light = static_cast<float>(0.78 + 0.22 * std::max(0.0, std::sin(el)));
  s.glare = a.glare && a.sun_elevation_deg > 0.0;
  s.sun_glow = a.sun_elevation_deg > -2.0 ? 1.0f : 0.0f;
  s.fog_k = 3.0 / a.fog_visibility_m;
  constexpr double kMaxOptical = 12.0;
  s.fog_lut_scale = 1024 / kMaxOptical;
  for (int i = 0; i <= 1024; ++i) s.fog_lut[i] = static_cast<float>(std::exp(-i / s.fog_lut_scale));
  for (int i = 0; i <= 256; ++i) {
    s.sky_lut[i] = Mix(kHorizon, kZenith, static_cast<float>(std::sqrt(i / 256.0)));
  }
  s.water_lit = kWater * s.light;
  s.slush_lit = kSlush * s.light;
  s.clear_lit = kClearIce * s.light;
  return s;
}

float FogTransmission(const Shading& s, double distance) {
  const double f = s.fog_k * distance * s.fog_lut_scale;
  if (f >= 1024.0) return 0.0f;
  return s.fog_lut[static_cast<int>(f)];
}

// Sky colour for a unit direction (elevation sine sin_el), with a glow around the sun.
Bgr SkyColour(const Shading& s, double sin_el, const Eigen::Vector3d& dir_unit) {
  const double f = std::clamp(sin_el, 0.0, 1.0) * 256.0;
  Bgr c = s.sky_lut[static_cast<int>(f)];
  if (s.sun_glow > 0.0f) {
    const double c1 = dir_unit.dot(s.sun);
    if (c1 > 0.8) {  // c^32 < 1e-3 below
      double p = c1 * c1;
      p *= p;
      p *= p;
      p *= p;
      p *= p;  // c^32
      const float g = static_cast<float>(60.0 * p);
      c = c + Bgr{g * 0.7f, g * 0.9f, g};
    }
  }
  return c;
}

inline std::uint8_t Sat(float v) {
  const int i = static_cast<int>(v + 0.5f);
  return static_cast<std::uint8_t>(i < 0 ? 0 : (i > 255 ? 255 : i));  // cmov, no branches
}

inline void Store(const Bgr& c, std::uint8_t* px) {
  px[0] = Sat(c.b);
  px[1] = Sat(c.g);
  px[2] = Sat(c.r);
}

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
void WaterTerms(const int* __restrict tex_a, const float* __restrict uz, int n,
                float* __restrict fresnel, int* __restrict sky_index) {
  int u = 0;
#if defined(__SSE2__)
  const __m128d lo = _mm_set1_pd(0.005), hi = _mm_set1_pd(1.0), one = _mm_set1_pd(1.0);
  const __m128d k06 = _mm_set1_pd(0.6), k098 = _mm_set1_pd(0.98), k002 = _mm_set1_pd(0.02);
  const __m128d k256 = _mm_set1_pd(256.0);
  for (; u + 2 <= n; u += 2) {
    // ripple = (tex - 128) / 128 is exact in float and in double.
    const __m128i t = _mm_set_epi32(0, 0, tex_a[u + 1] - 128, tex_a[u] - 128);
    const __m128d ripple = _mm_mul_pd(_mm_cvtepi32_pd(t), _mm_set1_pd(1.0 / 128.0));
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
    const float ripple = (tex_a[u] - 128) * (1.0f / 128.0f);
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
    return c * (sh.light * (0.7f + 0.3f * detail));
  }
  const float ripple = (tex_a - 128) * (1.0f / 128.0f);
  if (cls == kMaskIce) {
    Bgr ice;
    const float detail = tex_b * (1.0f / 128.0f) - 1.0f;
    switch (surface) {
      case IceSurface::kClear:
        ice = Mix(sh.clear_lit, sky, 0.6f * fresnel) + Bgr{3, 3, 3} * detail;
        break;
      case IceSurface::kGrey:
        ice = kGreyIce * (sh.light * (1.0f + 0.07f * detail));
        break;
      case IceSurface::kSnow:
        ice = kSnow * (sh.light * (1.0f + 0.05f * detail));
        break;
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

Bgr ApplyFog(const Shading& sh, const Bgr& c, double distance) {
  return Mix(kHorizon, c, FogTransmission(sh, distance));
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

}  // namespace

void RenderGround(const FrameContext& ctx, const CameraRays& rays, cv::Mat* image, cv::Mat* mask) {
  const Shading sh = MakeShading(ctx.appearance);
  const float height = static_cast<float>(ctx.scenario->surface_up_m - rays.centre_enu.z());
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
    WaterTerms(tex_a, uz, w, fresnel, sky_index);
    FogRow(sh, dist, w, fog);
    float* px = colour;
    for (int u = 0; u < w; ++u, px += 3) {
      Bgr c;
      if (cls[u] == kMaskSky) {
        c = SkyColour(sh, uz[u], Eigen::Vector3d(ux[u], uy[u], uz[u]));
      } else {
        const Bgr ground =
            ShadeGround(sh, ctx.surface, cls[u], shore_sd[u], ice_sd[u], tex_a[u], tex_b[u],
                        fresnel[u], sh.sky_lut[sky_index[u]], ux[u], uy[u], uz[u]);
        c = Mix(kHorizon, ground, fog[u]);
      }
      px[0] = c.b;
      px[1] = c.g;
      px[2] = c.r;
    }
    if (mask) std::copy(cls, cls + w, mask->ptr<std::uint8_t>(v));
    RoundToBytes(colour, 3 * w, image->ptr<std::uint8_t>(v));
  }
}

namespace {

// Pixel rectangle an object can cover: its undistorted bounding box's outline, distorted.
cv::Rect ObjectPixelBox(const CameraRays& rays, const std::vector<Eigen::Vector3d>& corners) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  int in_front = 0;
  for (const auto& p : corners) {
    const Eigen::Vector3d q = p - rays.centre_enu;
    const double z = q.dot(rays.forward);
    if (z <= 0.05) continue;
    ++in_front;
    const double x = q.dot(rays.right) / z;
    const double y = q.dot(rays.down) / z;
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  const cv::Rect full(0, 0, rays.width, rays.height);
  if (in_front == 0) return {};
  if (in_front < static_cast<int>(corners.size())) return full;  // straddles the camera plane
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  constexpr int kSteps = 24;
  for (int i = 0; i <= kSteps; ++i) {
    const double a = static_cast<double>(i) / kSteps;
    const double xs[4] = {x0 + a * (x1 - x0), x0 + a * (x1 - x0), x0, x1};
    const double ys[4] = {y0, y1, y0 + a * (y1 - y0), y0 + a * (y1 - y0)};
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d px = rays.Distort(xs[k], ys[k]);
      u0 = std::min(u0, px.x());
      u1 = std::max(u1, px.x());
      v0 = std::min(v0, px.y());
      v1 = std::max(v1, px.y());
    }
  }
  if (u1 < -2 || v1 < -2 || u0 > rays.width + 2 || v0 > rays.height + 2) return {};
  const int iu0 = static_cast<int>(std::floor(std::max(-10.0, u0))) - 2;
  const int iv0 = static_cast<int>(std::floor(std::max(-10.0, v0))) - 2;
  const int iu1 = static_cast<int>(std::ceil(std::min(rays.width + 10.0, u1))) + 2;
  const int iv1 = static_cast<int>(std::ceil(std::min(rays.height + 10.0, v1))) + 2;
  return cv::Rect(iu0, iv0, iu1 - iu0 + 1, iv1 - iv0 + 1) & full;
}

struct DrawItem {
  double distance;
  int box = -1;    // index into boxes, or
  int board = -1;  // index into boards
};

}  // namespace

void RenderObjects(const FrameContext& ctx, const CameraRays& rays, cv::Mat* image, cv::Mat* mask) {
  const StaticScene& sc = *ctx.scene;
  const Shading sh = MakeShading(ctx.appearance);
  std::vector<DrawItem> items;
  for (std::size_t i = 0; i < sc.boxes.size(); ++i) {
    const Eigen::Vector3d mid = 0.5 * (sc.boxes[i].min + sc.boxes[i].max);
    items.push_back({(mid - rays.centre_enu).norm(), static_cast<int>(i), -1});
  }
  for (std::size_t i = 0; i < sc.boards.size(); ++i) {
    items.push_back(
        {(sc.boards[i].centre - rays.centre_enu).norm() - 0.02, -1, static_cast<int>(i)});
  }
  std::sort(items.begin(), items.end(),
            [](const DrawItem& a, const DrawItem& b) { return a.distance > b.distance; });
  const Eigen::Vector3d& o = rays.centre_enu;
  for (const DrawItem& item : items) {
    if (item.box >= 0) {
      const BoxObject& b = sc.boxes[item.box];
      std::vector<Eigen::Vector3d> corners;
      for (int k = 0; k < 8; ++k) {
        corners.emplace_back(k & 1 ? b.max.x() : b.min.x(), k & 2 ? b.max.y() : b.min.y(),
                             k & 4 ? b.max.z() : b.min.z());
      }
      const cv::Rect roi = ObjectPixelBox(rays, corners);
      for (int v = roi.y; v < roi.y + roi.height; ++v) {
        for (int u = roi.x; u < roi.x + roi.width; ++u) {
          double xu, yu;
          rays.Undistorted(u, v, &xu, &yu);
          const Eigen::Vector3d dir = rays.Ray(xu, yu);
          double t;
          Eigen::Vector3d normal;
          if (!IntersectBox(b, o, dir, &t, &normal)) continue;
          const float lambert = static_cast<float>(std::max(0.0, normal.dot(sh.sun)));
          const Bgr c{b.bgr.x(), b.bgr.y(), b.bgr.z()};
          Store(ApplyFog(sh, c * (sh.light * (0.55f + 0.6f * lambert)), t * dir.norm()),
                image->ptr<std::uint8_t>(v) + 3 * u);
          if (mask) mask->ptr<std::uint8_t>(v)[u] = kMaskLand;
        }
      }
      continue;
    }
    const GcpBoard& bd = sc.boards[item.board];
    const cv::Mat& cells = sc.marker_cells[item.board];
    const double half = 0.5 * bd.panel_m;
    std::vector<Eigen::Vector3d> corners;
    for (int k = 0; k < 4; ++k) {
      corners.push_back(bd.centre + half * ((k & 1) ? 1 : -1) * bd.right +
                        half * ((k & 2) ? 1 : -1) * bd.down);
    }
    const cv::Rect roi = ObjectPixelBox(rays, corners);
    // 4x4 supersampling: the marker edges are anti-aliased, which detectors expect.
    constexpr int kSs = 4;
    for (int v = roi.y; v < roi.y + roi.height; ++v) {
      for (int u = roi.x; u < roi.x + roi.width; ++u) {
        float sum = 0.0f;
        int hits = 0;
        double t_hit = 0.0;
        for (int sy = 0; sy < kSs; ++sy) {
          for (int sx = 0; sx < kSs; ++sx) {
            const double xdd = rays.xd[u] + ((sx + 0.5) / kSs - 0.5) / rays.k.f_px;
            const double ydd = rays.yd[v] + ((sy + 0.5) / kSs - 0.5) / rays.k.f_px;
            double xu, yu;
            rays.UndistortedAt(xdd, ydd, &xu, &yu);
            const Eigen::Vector3d dir = rays.Ray(xu, yu);
            const double denom = dir.dot(bd.normal);
            if (std::abs(denom) < 1e-12) continue;
            const double t = (bd.centre - o).dot(bd.normal) / denom;
            if (t <= 0.0) continue;
            const Eigen::Vector3d q = o + t * dir - bd.centre;
            const double a = q.dot(bd.right);
            const double b = q.dot(bd.down);
            if (std::abs(a) > half || std::abs(b) > half) continue;
            float value = 125.0f;  // back of the panel
            if (denom < 0.0) {
              value = 225.0f;
              const double hm = 0.5 * bd.marker_m;
              if (std::abs(a) < hm && std::abs(b) < hm) {
                const int col = std::clamp(static_cast<int>((a + hm) / bd.marker_m * cells.cols), 0,
                                           cells.cols - 1);
                const int row = std::clamp(static_cast<int>((b + hm) / bd.marker_m * cells.rows), 0,
                                           cells.rows - 1);
                value = cells.at<std::uint8_t>(row, col) ? 225.0f : 22.0f;
              }
            }
            sum += value;
            ++hits;
            t_hit = t * dir.norm();
          }
        }
        if (hits == 0) continue;
        std::uint8_t* px = image->ptr<std::uint8_t>(v) + 3 * u;
        const float cover = static_cast<float>(hits) / (kSs * kSs);
        const float val = sum / hits;
        const Bgr panel = ApplyFog(sh, Bgr{val, val, val} * (0.85f + 0.15f * sh.light), t_hit);
        const Bgr behind{static_cast<float>(px[0]), static_cast<float>(px[1]),
                         static_cast<float>(px[2])};
        Store(Mix(behind, panel, cover), px);
        if (mask && cover >= 0.5f) mask->ptr<std::uint8_t>(v)[u] = kMaskLand;
      }
    }
  }
}

StaticScene MakeStaticScene(const Scenario& scenario, const RenderOptions& options) {
  StaticScene sc;
  sc.grid = MakeBevGrid(scenario.reservoir, options.bev_cell_m);
  // Shore and ice share one interleaved raster per epoch (BuildSceneRaster).
  sc.shore = BuildShoreRaster(sc.grid, scenario.reservoir);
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
