#include "drivers/wait_idle.h"

#include <cmath>
#include <stdexcept>
#include <thread>

namespace icewatch::drivers {

void WaitIdleOptions::Check() const {
  if (timeout.count() <= 0 || stable_for.count() <= 0 || poll_interval.count() <= 0) {
    throw std::invalid_argument("wait-idle: timeout, stable_for and poll_interval must be > 0 ms");
  }
  if (!(tolerance_deg >= 0.0)) throw std::invalid_argument("wait-idle: tolerance_deg must be >= 0");
}

namespace {
bool Same(const PtzPosition& a, const PtzPosition& b, double tol) {
  return std::abs(a.pan_deg - b.pan_deg) <= tol && std::abs(a.tilt_deg - b.tilt_deg) <= tol &&
         std::abs(a.zoom - b.zoom) * 100.0 <= tol;
}
}  // namespace

WaitIdleResult WaitUntilIdle(PtzDriver& driver, const WaitIdleOptions& options,
                             const std::function<void(std::chrono::milliseconds)>& sleep) {
  options.Check();
  using Steady = std::chrono::steady_clock;
  const auto start = Steady::now();
  auto do_sleep = [&](std::chrono::milliseconds d) {
    if (sleep)
      sleep(d);
    else
      std::this_thread::sleep_for(d);
  };
  WaitIdleResult result;
  std::optional<PtzPosition> anchor;  // position the stability window started at
  Steady::time_point anchor_at{};
  bool seen_moving = false;
  int idle_streak = 0;
  while (true) {
    const auto now = Steady::now();
    result.elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(now - start);
    if (result.elapsed >= options.timeout) {
      result.outcome = WaitIdleOutcome::kTimeout;
      return result;
    }
    PtzStatus status = driver.GetStatus();
    ++result.polls;
    const auto polled_at = Steady::now();
    if (status.move_status == MoveStatus::kMoving) seen_moving = true;
    idle_streak = status.move_status == MoveStatus::kIdle ? idle_streak + 1 : 0;
    if (!anchor || !Same(*anchor, status.position, options.tolerance_deg)) {
      anchor = status.position;
      anchor_at = polled_at;
    }
    result.last_status = status;
    // IDLE after MOVING is a real transition; two IDLE reads with an unchanged position too
    // only if the position has also been still for the stability window (a stuck IDLE).
    if (options.trust_move_status && seen_moving && idle_streak >= 1) {
      result.outcome = WaitIdleOutcome::kIdle;
      return result;
    }
    if (polled_at - anchor_at >= options.stable_for) {
      result.outcome = WaitIdleOutcome::kStable;
      return result;
    }
    const auto remaining = options.timeout - std::chrono::duration_cast<std::chrono::milliseconds>(
                                                 Steady::now() - start);
    if (remaining.count() <= 0) continue;
    do_sleep(std::min(options.poll_interval, remaining));
  }
}

}  // namespace icewatch::drivers
