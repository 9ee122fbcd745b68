// Converting between a camera's ONVIF position spaces and degrees.
#pragma once

#include <string>

#include "drivers/onvif/onvif_parse.h"
#include "drivers/ptz_driver.h"

namespace icewatch::drivers::onvif {

// Degrees the generic normalised space spans on this camera (from the per-camera config).
// direction -1 means the generic axis runs against ours (pan clockwise, tilt down positive).
struct PositionMapping {
  Range pan_deg{-180.0, 180.0};
  Range tilt_deg{-90.0, 90.0};
  int pan_direction = 1;
  int tilt_direction = 1;
  void Check() const;  // throws std::invalid_argument naming the field
};

// The absolute spaces a driver moves and reads in.
struct SpacePlan {
  Space pan_tilt;  // chosen absolute pan/tilt space
  bool pan_tilt_degrees = false;
  Space generic_pan_tilt;  // the generic space and its range, for status in that space
  Space zoom;
  bool has_zoom = false;
};

bool IsDegreeSpace(const std::string& uri);
// Prefers a degree space, then the generic space, then the first advertised.
SpacePlan PlanSpaces(const PtzSpaces& spaces);

PtzPosition ToDegrees(double x, double y, double zoom, const std::string& pan_tilt_space,
                      const SpacePlan& plan, const PositionMapping& mapping);
// Target in the plan's chosen spaces: {x, y, zoom}.
struct SpacePosition {
  double x = 0.0, y = 0.0, zoom = 0.0;
};
SpacePosition FromDegrees(const PtzPosition& position, const SpacePlan& plan,
                          const PositionMapping& mapping);

}  // namespace icewatch::drivers::onvif
