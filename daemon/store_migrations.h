// The schema's history: migration i (1-based) takes PRAGMA user_version from i-1 to i.
// Never edit a released migration; append a new one.
#pragma once

#include <vector>

namespace icewatch::daemon {

const std::vector<const char*>& StoreMigrations();

}  // namespace icewatch::daemon
