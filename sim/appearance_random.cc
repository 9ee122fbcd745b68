#include "sim/appearance_random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace icewatch::sim {
namespace {

// SplitMix64: the same sequence on every platform (the standard distributions are not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  double Uniform() {  // [0, 1)
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
  }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  bool Chance(double p) { return Uniform() < p; }
  int Index(int n) { return std::min(n - 1, static_cast<int>(Uniform() * n)); }

 private:
  std::uint64_t state_;
};

double SrgbToLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double LinearToSrgb(double c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

constexpr double kWhiteX = 0.95047, kWhiteZ = 1.08883;  // D65

// A colour of rendered lightness l_target (L*) once the renderer has scaled it by `light`:
// the Lab colour (l_target, a, b) divided by light, clamped to 0..255.
Eigen::Vector3f SurfaceColour(double l_target, double a, double b, double light) {
  const Eigen::Vector3f seen = BgrFromLab(l_target, a, b);
  return (seen / static_cast<float>(light)).cwiseMin(255.0f);
}

enum Tint { kBlue, kGrey, kDark, kGreen, kBrown, kTints };

// Water body colour per tint class (L*, a*, b*): inside the real frames' a*/b* span; the
// classes do not overlap, so AppearanceClass reads the class back from the colour.
Eigen::Vector3f WaterColour(Tint tint, Rng* rng) {
  switch (tint) {
    case kBlue:
      return BgrFromLab(rng->Uniform(30, 48), rng->Uniform(-4, 1), rng->Uniform(-16, -7));
    case kGrey:
      return BgrFromLab(rng->Uniform(30, 50), rng->Uniform(-2, 1.5), rng->Uniform(-2.5, 2.5));
    case kDark:
      return BgrFromLab(rng->Uniform(12, 24), rng->Uniform(-3, 1), rng->Uniform(-4, 3));
    case kGreen:
      return BgrFromLab(rng->Uniform(25, 45), rng->Uniform(-12.6, -6), rng->Uniform(-2, 6));
    default:
      return BgrFromLab(rng->Uniform(25, 45), rng->Uniform(0, 3), rng->Uniform(4, 10));
  }
}

const char* TintName(const Eigen::Vector3f& water_bgr) {
  const Eigen::Vector3d lab = LabFromBgr(water_bgr);
  if (lab.x() < 25.0) return "dark";
  if (lab.y() < -5.0) return "green";
  if (lab.z() < -5.0) return "blue";
  if (lab.z() > 3.5) return "brown";
  return "grey";
}

double MeanGrey(const Eigen::Vector3f& bgr) { return (bgr.x() + bgr.y() + bgr.z()) / 3.0; }

}  // namespace

Eigen::Vector3f BgrFromLab(double l, double a, double b) {
  const double fy = (l + 16.0) / 116.0, fx = fy + a / 500.0, fz = fy - b / 200.0;
  const auto inv = [](double f) {
    return f > 6.0 / 29.0 ? f * f * f : 3.0 * (6.0 / 29.0) * (6.0 / 29.0) * (f - 4.0 / 29.0);
  };
  const double x = kWhiteX * inv(fx), y = inv(fy), z = kWhiteZ * inv(fz);
  const double r = 3.2404542 * x - 1.5371385 * y - 0.4985314 * z;
  const double g = -0.9692660 * x + 1.8760108 * y + 0.0415560 * z;
  const double bl = 0.0556434 * x - 0.2040259 * y + 1.0572252 * z;
  const auto byte = [](double c) {
    return static_cast<float>(
        std::clamp(255.0 * LinearToSrgb(std::clamp(c, 0.0, 1.0)), 0.0, 255.0));
  };
  return {byte(bl), byte(g), byte(r)};
}

Eigen::Vector3d LabFromBgr(const Eigen::Vector3f& bgr) {
  const double b = SrgbToLinear(bgr.x() / 255.0), g = SrgbToLinear(bgr.y() / 255.0),
               r = SrgbToLinear(bgr.z() / 255.0);
  const double x = (0.4124564 * r + 0.3575761 * g + 0.1804375 * b) / kWhiteX;
  const double y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
  const double z = (0.0193339 * r + 0.1191920 * g + 0.9503041 * b) / kWhiteZ;
  const auto f = [](double t) {
    return t > 216.0 / 24389.0 ? std::cbrt(t) : (24389.0 / 27.0 * t + 16.0) / 116.0;
  };
  return {116.0 * f(y) - 16.0, 500.0 * (f(x) - f(y)), 200.0 * (f(y) - f(z))};
}

double DiffuseLight(const Appearance& a) {
  const double el = a.sun_elevation_deg * (std::numbers::pi / 180.0);
  // Overcast: the light of a uniform sky, whatever the sun's elevation behind the clouds.
  const double sun_term = a.sky == SkyKind::kOvercast ? 0.35 : std::max(0.0, std::sin(el));
  return (0.78 + 0.22 * sun_term) * a.light;
}

Appearance RandomAppearance(unsigned seed, IceSurface surface, bool ice_present) {
  Rng rng(0x1CE0A77EA2ULL ^ (static_cast<std::uint64_t>(seed) << 8) ^
          static_cast<std::uint64_t>(surface));
  Appearance a;
  // Sky and sun: a winter sun, never high; any azimuth (as if the site's cameras could face any
  // way), so that glare on the water and the sun's glow are sometimes in view.
  a.sky = rng.Chance(0.5) ? SkyKind::kOvercast : SkyKind::kClear;
  a.sun_azimuth_deg = rng.Uniform(0.0, 360.0);
  const bool low_sun = rng.Chance(0.35);
  a.sun_elevation_deg = low_sun ? rng.Uniform(2.0, 10.0) : rng.Uniform(10.0, 28.0);
  a.glare = a.sky == SkyKind::kClear && low_sun && rng.Chance(0.6);
  // Atmosphere: fog sometimes, haze more often.
  const double atmosphere = rng.Uniform();
  a.fog_visibility_m = atmosphere < 0.15  ? rng.Uniform(350.0, 1400.0)
                       : atmosphere < 0.4 ? rng.Uniform(2000.0, 6000.0)
                                          : rng.Uniform(8000.0, 20000.0);
  // Light: snow's rendered lightness, dull under overcast, brighter in sunshine; every surface
  // shares the light.
  a.snow_bgr = BgrFromLab(rng.Uniform(93.0, 98.0), rng.Uniform(-1.0, 1.0), rng.Uniform(-2.0, 2.5));
  const double snow_l =
      a.sky == SkyKind::kOvercast ? rng.Uniform(44.0, 68.0) : rng.Uniform(56.0, 84.0);
  a.light = 1.0;
  const double base = DiffuseLight(a);
  const double snow_seen = MeanGrey(BgrFromLab(snow_l, 0.0, 0.0));
  a.light = std::clamp(snow_seen / (MeanGrey(a.snow_bgr) * base), 0.3, 1.5);
  const double lit = DiffuseLight(a);
  // Water: tint class, then the mirror: calm water mirrors, rippled water blurs it.
  a.water_bgr = WaterColour(static_cast<Tint>(rng.Index(kTints)), &rng);
  if (rng.Chance(0.5)) {
    a.reflection = rng.Uniform(0.5, 0.95);
    a.ripple = rng.Uniform(0.0, 0.6);
  } else {
    a.reflection = rng.Uniform(0.0, 0.45);
    a.ripple = rng.Uniform(0.6, 2.0);
  }
  a.treeline_m = rng.Chance(0.75) ? rng.Uniform(6.0, 25.0) : 0.0;
  // Ice surface colours, as rendered lightness under this light.
  a.grey_ice_bgr =
      SurfaceColour(rng.Uniform(31.0, 53.0), rng.Uniform(-1.4, 2.7), rng.Uniform(0.9, 2.4), lit);
  a.clear_ice_bgr =
      SurfaceColour(rng.Uniform(12.0, 32.0), rng.Uniform(-3.0, 1.0), rng.Uniform(-6.0, 1.0), lit);
  switch (surface) {
    case IceSurface::kSnow:
      a.wet = rng.Chance(0.2) ? rng.Uniform(0.2, 0.6) : 0.0;
      break;
    case IceSurface::kGrey:
      a.wet = rng.Chance(0.4) ? rng.Uniform(0.2, 0.8) : 0.0;
      break;
    case IceSurface::kClear:
      a.wet = rng.Chance(0.2) ? rng.Uniform(0.05, 0.3) : 0.0;
      break;
  }
  a.noise_sigma = rng.Uniform(1.0, 3.5);
  a.jpeg_quality = static_cast<int>(std::lround(rng.Uniform(70.0, 92.0)));
  // Snow on the land: the lake holds snow only in a snowy spell, and then the shore is white
  // too (bare patches where the wind or the sun took it); bare ice comes with or without snow
  // on the land; open water with snow on the land is an early snowfall before freeze-up.
  const double p_snowy = !ice_present                  ? 0.1
                         : surface == IceSurface::kSnow ? 0.9
                                                        : 0.4;
  a.land_snow = rng.Chance(p_snowy) ? rng.Uniform(0.6, 1.0) : rng.Uniform(0.0, 0.2);
  return a;
}

std::string AppearanceClass(const Appearance& a, IceSurface surface) {
  std::string ice;
  const bool wet = a.wet >= 0.15;
  switch (surface) {
    case IceSurface::kSnow: {
      const Eigen::Vector3f seen = a.snow_bgr * static_cast<float>(DiffuseLight(a));
      ice = wet                                            ? "snow wet"
            : LabFromBgr(seen.cwiseMin(255.0f)).x() < 62.0 ? "snow dull"
                                                           : "snow bright";
      break;
    }
    case IceSurface::kGrey:
      ice = wet ? "grey ice wet" : "grey ice";
      break;
    case IceSurface::kClear:
      ice = "clear ice";
      break;
  }
  std::string sky;
  if (a.sky == SkyKind::kOvercast) {
    sky = "overcast";
  } else {
    sky = a.sun_elevation_deg < 10.0 ? "low sun" : "sun";
    if (a.glare && a.sun_elevation_deg > 0.0) sky += " glare";
  }
  std::string s = ice + ", " + sky + ", water " + TintName(a.water_bgr);
  if (a.reflection >= 0.5) s += " mirror";
  if (a.fog_visibility_m < 1500.0) {
    s += ", fog";
  } else if (a.fog_visibility_m < 7000.0) {
    s += ", haze";
  }
  return s;
}

}  // namespace icewatch::sim
