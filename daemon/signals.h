// SIGTERM/SIGINT and SIGHUP: the handlers only set flags; the main loop acts on them.
#pragma once

namespace icewatch::daemon {

void InstallSignalHandlers();
bool TerminateRequested();
// True once per SIGHUP received (clears the flag).
bool TakeReloadRequest();

}  // namespace icewatch::daemon
