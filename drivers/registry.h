// The explicit driver registry: every PTZ driver the daemon and `icewatch probe` can make.
// Adding a vendor: see drivers/DRIVER_TEMPLATE.md.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "drivers/camera_connection.h"
#include "drivers/ptz_driver.h"

namespace icewatch::drivers {

struct DriverInfo {
  std::string name;  // the CameraConnection::driver value
  std::string description;
  Capabilities capabilities;
};

const std::vector<DriverInfo>& ListDrivers();

// Throws std::invalid_argument naming the camera and the unknown driver (listing the known
// ones), a bad URL or a bad option. Does not connect.
std::unique_ptr<PtzDriver> MakePtzDriver(const CameraConnection& connection);

}  // namespace icewatch::drivers
