// The icewatch-scenario/1 format (DESIGN.md section 7): a simulated site with its ground truth.
// Read strictly: a missing or malformed field is an error naming its JSON path.
#pragma once

#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace icewatch::sim {

using Clock = std::chrono::system_clock;

// A piecewise-linear curve [[x, y], ...], x increasing.
using Curve = std::vector<std::pair<double, double>>;
double Interpolate(const Curve& curve, double x);  // clamps outside the range

struct GeoOrigin {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double h_m = 0.0;
};

struct SensorSpec {
  int width = 1920;
  int height = 1080;
  double pixel_um = 2.9;
};

struct LensSpec {
  Curve zoom_curve_mm;
  Curve k1;
  Curve k2;
};

struct PtzMechanicsSpec {
  double pan_speed_dps = 0.0;
  double tilt_speed_dps = 0.0;
  double zoom_full_range_s = 0.0;
  double settle_s = 0.0;
  double repeatability_deg = 0.0;
  double backlash_deg = 0.0;
  double report_resolution_deg = 0.0;
  double tilt_min_deg = 0.0;
  double tilt_max_deg = 90.0;
};

struct WindSpec {
  double jitter_deg = 0.0;
  double period_s = 1.0;
};

// The camera's true installation errors: unknown to the measuring side.
struct CameraTruth {
  double pan_zero_azimuth_deg = 0.0;
  double tilt_offset_deg = 0.0;
  double roll_deg = 0.0;
  double focal_scale = 1.0;
  Eigen::Vector2d principal_offset_px = Eigen::Vector2d::Zero();
  // The lens differs from its datasheet: true k1 = datasheet k1(zoom) + k1_offset at every zoom
  // (JSON truth.k1_offset, optional, default 0; generated sites draw it within +-0.02).
  double k1_offset = 0.0;
};

struct ScenarioCamera {
  std::string id;
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();  // optical centre, RTK
  SensorSpec sensor;
  LensSpec lens;
  PtzMechanicsSpec ptz;
  WindSpec wind;
  unsigned seed = 0;
  CameraTruth truth;
};

struct Gcp {
  std::string id;
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();  // surveyed (RTK): what the measuring side knows
  // Where the marker really stands (JSON truth_enu, optional; absent: the surveyed enu). The
  // renderer draws the board here; the measuring side must never read it.
  Eigen::Vector3d truth_enu = Eigen::Vector3d::Zero();
};

struct Landmark {
  std::string kind;
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();
  double height_m = 0.0;
  double width_m = 0.0;
};

// How a frame looks (weather, light, colours). The first six fields are required at the top level
// of a scenario; the others are optional (issue 18, docs/scenario-format.md) and their defaults
// render exactly the palette of the first format version. Colours are [b, g, r], 0..255.
enum class SkyKind { kClear, kOvercast };

struct Appearance {
  double sun_azimuth_deg = 180.0;   // degrees clockwise from north
  double sun_elevation_deg = 20.0;  // degrees above the horizon
  double fog_visibility_m = 10000.0;
  double noise_sigma = 0.0;  // sensor noise, grey levels (1 sigma)
  int jpeg_quality = 90;
  bool glare = false;  // sun glitter on open water (clear sky, sun above the horizon only)
  // Optional fields (issue 18).
  SkyKind sky = SkyKind::kClear;  // overcast: grey sky, diffuse light, no sun glow, no glare
  double light = 1.0;             // illumination multiplier, 0.3..1.5
  Eigen::Vector3f water_bgr = Eigen::Vector3f(78, 66, 48);  // the water's body colour
  double reflection = 0.0;  // 0..1: mirror image of shore, trees and landmarks on open water
  double ripple = 1.0;      // 0..2: wave amplitude scale (0 = mirror-flat)
  Eigen::Vector3f snow_bgr = Eigen::Vector3f(238, 238, 234);
  Eigen::Vector3f grey_ice_bgr = Eigen::Vector3f(152, 152, 148);
  Eigen::Vector3f clear_ice_bgr = Eigen::Vector3f(66, 62, 56);
  double wet = 0.0;         // 0..1: wetness of the ice surface (darker, more sky reflection)
  double treeline_m = 0.0;  // 0..40: height of the trees beyond the far shore (0 = none)
  // 0..1: share of the land's open ground (grass, soil, the gravel strip) under snow, in
  // patches (0 = bare land, as in the first version; 1 = the whole shore white). Snow on land is
  // the same material as snow_bgr under the same light.
  double land_snow = 0.0;
};

enum class IceSurface { kClear, kGrey, kSnow };

using Ring = std::vector<Eigen::Vector2d>;  // [e, n] vertices, not closed
using Polygon = std::vector<Ring>;          // exterior (CCW) then holes (CW)

struct IceEpoch {
  Clock::time_point from;
  std::string from_iso;
  IceSurface surface = IceSurface::kGrey;
  std::vector<Polygon> polygons;
  double truth_area_m2 = 0.0;
  Appearance appearance;  // the scenario's appearance with this epoch's overrides applied
  // Truth (JSON truth.water_level_offset_m, optional, default 0): the water surface of this epoch
  // stands at Scenario::surface_up_m + this (m, up positive). The renderer's plane; never read
  // by the measuring side.
  double water_level_offset_m = 0.0;
  // What the site's level gauge reads during this epoch (JSON gauge_up_m, ENU up of the surface
  // in m, optional): the measuring side MAY read it, as the daemon reads its site.surface.file
  // ({"surface_up_m": x}). Absent: the gauge reads Scenario::surface_up_m.
  std::optional<double> gauge_up_m;
};

struct Scenario {
  std::string name;
  GeoOrigin origin;
  double surface_up_m = 0.0;
  Ring reservoir;  // surveyed shoreline, CCW: what the measuring side knows
  // Truth (JSON truth.waterline, optional): the real waterline, CCW; empty: the survey is exact.
  // The renderer's land/water boundary and the truth areas' clip; never read by the measuring
  // side.
  Ring waterline;
  std::optional<double> reservoir_area_m2;
  std::vector<ScenarioCamera> cameras;
  std::vector<Gcp> gcps;
  std::vector<Landmark> landmarks;
  Appearance appearance;
  std::vector<IceEpoch> ice;  // sorted by from

  const ScenarioCamera* FindCamera(const std::string& id) const;
  // The true waterline: `waterline` if given, else the surveyed `reservoir`.
  const Ring& TrueWaterline() const { return waterline.empty() ? reservoir : waterline; }
  // The true water surface (ENU up, m) during epoch (nullptr: before the first epoch).
  double TrueSurfaceUp(const IceEpoch* epoch) const {
    return surface_up_m + (epoch ? epoch->water_level_offset_m : 0.0);
  }
  // The gauge reading during epoch: its gauge_up_m, else surface_up_m.
  double GaugeUp(const IceEpoch* epoch) const {
    return epoch && epoch->gauge_up_m ? *epoch->gauge_up_m : surface_up_m;
  }
  // The ice epoch in force at t (the last whose from <= t); nullptr before the first.
  const IceEpoch* IceAt(Clock::time_point t) const;
};

// Thrown for any problem with a scenario file; what() names the file and the JSON path.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

Scenario LoadScenario(const std::string& path);
Scenario ParseScenario(const std::string& json_text, const std::string& source_name);

// ISO 8601 UTC ("2026-12-05T00:00:00Z", fractional seconds allowed) <-> time point.
Clock::time_point ParseIsoTime(const std::string& iso);
std::string FormatIsoTime(Clock::time_point t);

}  // namespace icewatch::sim
