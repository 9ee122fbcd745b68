// systemd readiness and watchdog (sd_notify). No-ops when not started by systemd (no
// $NOTIFY_SOCKET).
#pragma once

#include <chrono>
#include <string>

namespace icewatch::daemon {

class Notifier {
 public:
  Notifier();
  void Ready(const std::string& status);  // READY=1, once the API listens
  void Reloading();
  void ReloadDone(const std::string& status);
  void Stopping();
  void Status(const std::string& status);
  // WATCHDOG=1 at most every half WatchdogSec; call from the main loop.
  void WatchdogTick();
  bool watchdog_enabled() const { return watchdog_interval_.count() > 0; }

 private:
  std::chrono::microseconds watchdog_interval_{0};
  std::chrono::steady_clock::time_point last_ping_{};
};

}  // namespace icewatch::daemon
