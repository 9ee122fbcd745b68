// Colours and per-frame shading constants shared by the renderer's ground and object passes
// (internal to sim/: render_scene.cc and render_objects.cc).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "sim/appearance_random.h"
#include "sim/scenario.h"

namespace icewatch::sim {

constexpr double kDegToRad = std::numbers::pi / 180.0;

struct Bgr {
  float b = 0, g = 0, r = 0;
  Bgr operator*(float s) const { return {b * s, g * s, r * s}; }
  Bgr operator+(const Bgr& o) const { return {b + o.b, g + o.g, r + o.r}; }
};
inline Bgr Mix(const Bgr& a, const Bgr& b, float w) { return a * (1.0f - w) + b * w; }

const Bgr kHorizon{200, 196, 192};
const Bgr kZenith{190, 138, 92};
const Bgr kSlush{112, 112, 106};
const Bgr kSoil{62, 84, 104};
const Bgr kGrass{70, 106, 92};
const Bgr kGravel{120, 126, 130};

// The overcast sky (the camera's exposure follows the scene, so it stays light grey) and the
// tree line beyond the far shore (winter conifers; bare grey-brown deciduous trees).
const Bgr kOvercastHorizon{200, 199, 196};
const Bgr kOvercastZenith{218, 217, 215};
const Bgr kConifer{38, 50, 42};
const Bgr kBareTrees{72, 78, 84};

inline Bgr ToBgr(const Eigen::Vector3f& v) { return {v.x(), v.y(), v.z()}; }

// Per-frame constants for shading.
struct Shading {
  Eigen::Vector3d sun = Eigen::Vector3d::UnitZ();
  float light = 1.0f;  // diffuse illumination factor
  bool glare = false;
  bool overcast = false;  // diffuse light: no sun-facing shading on objects
  double fog_k = 0.0;  // 3 / visibility: 5% contrast left at the visibility distance
  std::array<float, 1025> fog_lut{};
  double fog_lut_scale = 0.0;  // entries per unit of fog_k * distance
  float sun_glow = 0.0f;
  std::array<Bgr, 257> sky_lut{};       // sky colour by elevation sine 0..1
  Bgr horizon = kHorizon;               // the sky at the horizon, also the fog's colour
  Bgr water_lit, slush_lit, clear_lit;  // the base colours times light, once per frame
  Bgr grey_ice, snow;  // before light (the water, ice and snow colours: Appearance)
  float ripple_scale = 1.0f;  // Appearance::ripple
  float reflection = 0.0f;    // Appearance::reflection
  float wet = 0.0f;           // Appearance::wet
  float treeline_m = 0.0f;    // Appearance::treeline_m
  float land_snow = 0.0f;     // Appearance::land_snow
};

inline Shading MakeShading(const Appearance& a) {
  Shading s;
  const double az = a.sun_azimuth_deg * kDegToRad;
  const double el = a.sun_elevation_deg * kDegToRad;
  s.sun = Eigen::Vector3d(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
  s.overcast = a.sky == SkyKind::kOvercast;
  s.light = static_cast<float>(DiffuseLight(a));
  s.glare = a.glare && a.sun_elevation_deg > 0.0 && !s.overcast;
  s.sun_glow = a.sun_elevation_deg > -2.0 && !s.overcast ? 1.0f : 0.0f;
  s.fog_k = 3.0 / a.fog_visibility_m;
  constexpr double kMaxOptical = 12.0;
  s.fog_lut_scale = 1024 / kMaxOptical;
  for (int i = 0; i <= 1024; ++i) s.fog_lut[i] = static_cast<float>(std::exp(-i / s.fog_lut_scale));
  // The sky follows the light only partly (the exposure adapts): x (0.5 + 0.5 light), 1 at 1.
  const float sky_gain = static_cast<float>(0.5 + 0.5 * a.light);
  const Bgr horizon = s.overcast ? kOvercastHorizon : kHorizon;
  const Bgr zenith = s.overcast ? kOvercastZenith : kZenith;
  for (int i = 0; i <= 256; ++i) {
    s.sky_lut[i] = Mix(horizon, zenith, static_cast<float>(std::sqrt(i / 256.0))) * sky_gain;
  }
  s.horizon = horizon * sky_gain;
  s.water_lit = ToBgr(a.water_bgr) * s.light;
  s.slush_lit = kSlush * s.light;
  s.clear_lit = ToBgr(a.clear_ice_bgr) * s.light;
  s.grey_ice = ToBgr(a.grey_ice_bgr);
  s.snow = ToBgr(a.snow_bgr);
  s.ripple_scale = static_cast<float>(a.ripple);
  s.reflection = static_cast<float>(a.reflection);
  s.wet = static_cast<float>(a.wet);
  s.treeline_m = static_cast<float>(a.treeline_m);
  s.land_snow = static_cast<float>(a.land_snow);
  return s;
}

inline float FogTransmission(const Shading& s, double distance) {
  const double f = s.fog_k * distance * s.fog_lut_scale;
  if (f >= 1024.0) return 0.0f;
  return s.fog_lut[static_cast<int>(f)];
}

// Sky colour for a unit direction (elevation sine sin_el), with a glow around the sun.
inline Bgr SkyColour(const Shading& s, double sin_el, const Eigen::Vector3d& dir_unit) {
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

inline Bgr ApplyFog(const Shading& sh, const Bgr& c, double distance) {
  return Mix(sh.horizon, c, FogTransmission(sh, distance));
}

}  // namespace icewatch::sim
