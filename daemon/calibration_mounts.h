// The site calibration (icewatch calibrate --out, icewatch-calibration/1) applied to aiming:
// generated stations point each camera with cameras[].mapping, so the solved mount offsets
// replace the configured ones there; the stereo measurer reads the same file for measuring.
#pragma once

#include <string>
#include <vector>

#include "daemon/config.h"

namespace icewatch::daemon {

// Replaces cameras[].mapping (pan-zero azimuth, tilt offset) by the calibration file's solved
// mount of each camera it lists. Returns one line per problem (unreadable file, bad JSON,
// unknown camera); the configured mapping stays for cameras it could not apply.
std::vector<std::string> ApplyCalibrationMounts(Config* config);

}  // namespace icewatch::daemon
