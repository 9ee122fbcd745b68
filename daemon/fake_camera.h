// driver "fake": an in-process stand-in camera for tests and dry runs (no network, no optics).
// Moves take move_ms, frames are flat grey images. url options (query string of fake://):
//   move_ms=300       duration of every move
//   width=640&height=360
//   fail_after_moves=N  after N moves every call fails as unreachable (a camera going down)
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "daemon/config.h"
#include "drivers/frame_source.h"
#include "drivers/ptz_driver.h"

namespace icewatch::daemon {

struct FakeCameraOptions {
  int move_ms = 300;
  int settle_ms = 0;  // after the move: at the target, still reporting MOVING
  int width = 640;
  int height = 360;
  int fail_after_moves = -1;  // never
};
// Throws std::invalid_argument naming the bad option.
FakeCameraOptions ParseFakeUrl(const std::string& url);

class FakeCameraState;

struct FakeCamera {
  std::unique_ptr<drivers::PtzDriver> ptz;
  std::unique_ptr<drivers::FrameSource> frames;
};
FakeCamera MakeFakeCamera(const std::string& camera_id, const FakeCameraOptions& options);

}  // namespace icewatch::daemon
