// SIGHUP reload, as mosquitto does it: parse the file aside, validate, and swap only if valid;
// keys that cannot change at runtime keep their running values and are logged.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "daemon/config.h"

namespace icewatch::daemon {

struct ReloadResult {
  std::optional<Config> config;          // the config to run with; nullopt = keep the old one
  std::vector<std::string> errors;       // why the new file was refused
  std::vector<std::string> kept;         // keys that differ but need a restart
};

ReloadResult PrepareReload(const Config& running, const std::string& path);

}  // namespace icewatch::daemon
