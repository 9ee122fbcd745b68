#include "daemon/notify.h"

#include <systemd/sd-daemon.h>
#include <unistd.h>

namespace icewatch::daemon {

Notifier::Notifier() {
  uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_interval_ = std::chrono::microseconds(usec / 2);
}

void Notifier::Ready(const std::string& status) {
  sd_notifyf(0, "READY=1\nSTATUS=%s\nMAINPID=%d", status.c_str(), static_cast<int>(getpid()));
}

void Notifier::Reloading() { sd_notify(0, "RELOADING=1"); }

void Notifier::ReloadDone(const std::string& status) {
  sd_notifyf(0, "READY=1\nSTATUS=%s", status.c_str());
}

void Notifier::Stopping() { sd_notify(0, "STOPPING=1"); }

void Notifier::Status(const std::string& status) { sd_notifyf(0, "STATUS=%s", status.c_str()); }

void Notifier::WatchdogTick() {
  if (!watchdog_enabled()) return;
  auto now = std::chrono::steady_clock::now();
  if (now - last_ping_ < watchdog_interval_) return;
  last_ping_ = now;
  sd_notify(0, "WATCHDOG=1");
}

}  // namespace icewatch::daemon
