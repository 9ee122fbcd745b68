// Makes a camera's PTZ driver and frame source from its config: the drivers/ registry for real
// cameras, the in-process fake for "fake". Passwords are read here and never logged.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "daemon/config.h"
#include "drivers/frame_source.h"
#include "drivers/ptz_driver.h"

namespace icewatch::daemon {

struct CameraIo {
  std::unique_ptr<drivers::PtzDriver> ptz;
  std::unique_ptr<drivers::FrameSource> frames;
  // For drivers whose stream URI is known only after Connect(): makes the frame source then.
  std::function<std::unique_ptr<drivers::FrameSource>(drivers::PtzDriver&)> frames_after_connect;
  std::string unavailable;  // why there is no driver (the camera stays offline), or ""
};

CameraIo MakeCameraIo(const CameraConfig& camera);

}  // namespace icewatch::daemon
