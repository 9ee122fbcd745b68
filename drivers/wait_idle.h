// Poll a PTZ head until it has stopped: MoveStatus IDLE (after having seen the command take
// effect) or, for heads whose MoveStatus never changes or is absent, a position that has been
// stable for `stable_for`. Never blocks past `timeout`.
#pragma once

#include <chrono>
#include <functional>
#include <optional>

#include "drivers/ptz_driver.h"

namespace icewatch::drivers {

struct WaitIdleOptions {
  std::chrono::milliseconds timeout{30000};
  std::chrono::milliseconds stable_for{1500};
  std::chrono::milliseconds poll_interval{200};
  double tolerance_deg = 0.05;  // pan/tilt change below this counts as still; zoom * 100 likewise
  // Trust MoveStatus IDLE only after this long since the command (a head may report IDLE for a
  // moment before it starts to move); position stability is required in addition if the status
  // never read MOVING.
  bool trust_move_status = true;
  void Check() const;
};

enum class WaitIdleOutcome { kIdle, kStable, kTimeout };

struct WaitIdleResult {
  WaitIdleOutcome outcome = WaitIdleOutcome::kTimeout;
  std::optional<PtzStatus> last_status;
  int polls = 0;
  std::chrono::milliseconds elapsed{0};
};

// Calls driver.GetStatus() repeatedly; driver errors propagate (the caller decides on retries).
// sleep is injectable for tests (default: std::this_thread::sleep_for).
WaitIdleResult WaitUntilIdle(PtzDriver& driver, const WaitIdleOptions& options,
                             const std::function<void(std::chrono::milliseconds)>& sleep = {});

}  // namespace icewatch::drivers
