#include "daemon/signals.h"

#include <csignal>

namespace icewatch::daemon {

namespace {
volatile std::sig_atomic_t g_terminate = 0;
volatile std::sig_atomic_t g_reload = 0;

extern "C" void OnTerminate(int) { g_terminate = 1; }
extern "C" void OnHangup(int) { g_reload = 1; }
}  // namespace

void InstallSignalHandlers() {
  struct sigaction sa {};
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sa.sa_handler = OnTerminate;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  sa.sa_handler = OnHangup;
  sigaction(SIGHUP, &sa, nullptr);
  sa.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &sa, nullptr);  // a client hanging up must not kill the daemon
}

bool TerminateRequested() { return g_terminate != 0; }

bool TakeReloadRequest() {
  if (g_reload == 0) return false;
  g_reload = 0;
  return true;
}

}  // namespace icewatch::daemon
