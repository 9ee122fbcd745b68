// The measuring side's model of a simulated camera with the scenario's TRUE installation
// (mount offsets, focal scale, principal point), so a view rendered at a true pose is the right
// answer: for the tests and benchmarks that check measure/ against the renderer (measure/ itself
// never links sim/).
#pragma once

#include "measure/calibration.h"
#include "measure/camera_model.h"
#include "measure/ptz_pose.h"
#include "sim/scenario.h"

namespace icewatch::measure::testing {

// The lens datasheet of a scenario camera (what a user knows).
inline LensDatasheet LensOf(const sim::ScenarioCamera& c) {
  LensDatasheet lens;
  lens.width = c.sensor.width;
  lens.height = c.sensor.height;
  lens.pixel_um = c.sensor.pixel_um;
  lens.zoom_curve_mm = c.lens.zoom_curve_mm;
  lens.k1 = c.lens.k1;
  lens.k2 = c.lens.k2;
  return lens;
}

inline MountOffsets TrueMount(const sim::ScenarioCamera& c) {
  return {c.truth.pan_zero_azimuth_deg, c.truth.tilt_offset_deg, c.truth.roll_deg};
}

inline LensCalibration TrueLensCalibration(const sim::ScenarioCamera& c) {
  return {c.truth.focal_scale, c.truth.principal_offset_px};
}

// A calibration file's content equal to the truth.
inline CameraCalibration TrueCalibration(const sim::ScenarioCamera& c) {
  CameraCalibration cal;
  cal.mount = TrueMount(c);
  cal.principal_offset_px = c.truth.principal_offset_px;
  cal.focal_scale_by_zoom = {{0.0, c.truth.focal_scale}};
  return cal;
}

}  // namespace icewatch::measure::testing
