#include "drivers/onvif/position_space.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

namespace icewatch::drivers::onvif {

namespace {
double Lerp(double value, const Range& from, const Range& to, int direction) {
  double t = (value - from.min) / (from.max - from.min);
  if (direction < 0) t = 1.0 - t;
  return to.min + t * (to.max - to.min);
}
bool ValidRange(const Range& r) {
  return std::isfinite(r.min) && std::isfinite(r.max) && r.max > r.min;
}
}  // namespace

void PositionMapping::Check() const {
  if (!ValidRange(pan_deg)) {
    throw std::invalid_argument("position mapping pan_range_deg must be [min, max] with max > min");
  }
  if (!ValidRange(tilt_deg)) {
    throw std::invalid_argument(
        "position mapping tilt_range_deg must be [min, max] with max > min");
  }
  if (std::abs(pan_direction) != 1 || std::abs(tilt_direction) != 1) {
    throw std::invalid_argument("position mapping pan_direction/tilt_direction must be 1 or -1");
  }
}

bool IsDegreeSpace(const std::string& uri) {
  std::string lower(uri);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower.find("degree") != std::string::npos;
}

SpacePlan PlanSpaces(const PtzSpaces& spaces) {
  SpacePlan plan;
  plan.generic_pan_tilt = {kGenericPanTiltSpace, {-1.0, 1.0}, {-1.0, 1.0}};
  const Space* degrees = nullptr;
  for (const Space& s : spaces.absolute_pan_tilt) {
    if (!ValidRange(s.x) || !ValidRange(s.y)) continue;
    if (s.uri == kGenericPanTiltSpace) plan.generic_pan_tilt = s;
    if (degrees == nullptr && IsDegreeSpace(s.uri)) degrees = &s;
  }
  if (degrees != nullptr) {
    plan.pan_tilt = *degrees;
    plan.pan_tilt_degrees = true;
  } else {
    plan.pan_tilt = plan.generic_pan_tilt;
  }
  plan.zoom = {kGenericZoomSpace, {0.0, 1.0}, {}};
  for (const Space& s : spaces.absolute_zoom) {
    if (!ValidRange(s.x)) continue;
    if (!plan.has_zoom || s.uri == kGenericZoomSpace) {
      plan.zoom = s;
      plan.has_zoom = true;
    }
  }
  return plan;
}

PtzPosition ToDegrees(double x, double y, double zoom, const std::string& pan_tilt_space,
                      const SpacePlan& plan, const PositionMapping& mapping) {
  PtzPosition p;
  const bool degrees =
      pan_tilt_space.empty() ? plan.pan_tilt_degrees : IsDegreeSpace(pan_tilt_space);
  if (degrees) {
    p.pan_deg = mapping.pan_direction * x;
    p.tilt_deg = mapping.tilt_direction * y;
  } else {
    p.pan_deg = Lerp(x, plan.generic_pan_tilt.x, mapping.pan_deg, mapping.pan_direction);
    p.tilt_deg = Lerp(y, plan.generic_pan_tilt.y, mapping.tilt_deg, mapping.tilt_direction);
  }
  p.zoom = std::clamp((zoom - plan.zoom.x.min) / (plan.zoom.x.max - plan.zoom.x.min), 0.0, 1.0);
  return p;
}

SpacePosition FromDegrees(const PtzPosition& position, const SpacePlan& plan,
                          const PositionMapping& mapping) {
  SpacePosition s;
  if (plan.pan_tilt_degrees) {
    s.x = mapping.pan_direction * position.pan_deg;
    s.y = mapping.tilt_direction * position.tilt_deg;
  } else {
    s.x = Lerp(position.pan_deg, mapping.pan_deg, plan.generic_pan_tilt.x, mapping.pan_direction);
    s.y =
        Lerp(position.tilt_deg, mapping.tilt_deg, plan.generic_pan_tilt.y, mapping.tilt_direction);
  }
  s.x = std::clamp(s.x, plan.pan_tilt.x.min, plan.pan_tilt.x.max);
  s.y = std::clamp(s.y, plan.pan_tilt.y.min, plan.pan_tilt.y.max);
  s.zoom =
      plan.zoom.x.min + std::clamp(position.zoom, 0.0, 1.0) * (plan.zoom.x.max - plan.zoom.x.min);
  return s;
}

}  // namespace icewatch::drivers::onvif
