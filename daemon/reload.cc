#include "daemon/reload.h"

namespace icewatch::daemon {

namespace {
bool SameCamera(const CameraConfig& a, const CameraConfig& b) {
  return a.id == b.id && a.driver == b.driver && a.url == b.url && a.stream_url == b.stream_url &&
         a.profile == b.profile && a.username == b.username &&
         a.password_file == b.password_file && a.credential == b.credential &&
         a.driver_options == b.driver_options;
}
}  // namespace

ReloadResult PrepareReload(const Config& running, const std::string& path) {
  ReloadResult r;
  Config next;
  try {
    next = LoadConfig(path);
  } catch (const ConfigError& e) {
    for (const auto& i : e.issues()) r.errors.push_back(path + ": " + i.ToString());
    return r;
  }
  // Restart-only keys: the database, the listening socket, the camera connections.
  if (next.storage.database != running.storage.database) {
    r.kept.push_back("storage.database");
    next.storage.database = running.storage.database;
  }
  if (next.api.bind != running.api.bind || next.api.port != running.api.port) {
    r.kept.push_back("api.bind/api.port");
    next.api.bind = running.api.bind;
    next.api.port = running.api.port;
  }
  if (next.api.web_dir != running.api.web_dir) {
    r.kept.push_back("api.web_dir");
    next.api.web_dir = running.api.web_dir;
  }
  bool cameras_same = next.cameras.size() == running.cameras.size();
  for (size_t i = 0; cameras_same && i < next.cameras.size(); ++i) {
    cameras_same = SameCamera(next.cameras[i], running.cameras[i]);
  }
  if (!cameras_same) {
    r.kept.push_back("cameras (connections)");
    // Geometry (position, lens, mapping, timeouts) may change; connections may not.
    std::vector<CameraConfig> merged = running.cameras;
    for (auto& c : merged) {
      if (const CameraConfig* n = next.FindCamera(c.id); n && SameCamera(*n, c)) c = *n;
    }
    next.cameras = merged;
  } 
  // Patrols must still name running cameras.
  for (const auto& p : next.patrols) {
    for (const auto& st : p.stations) {
      for (const auto& [cam, t] : st.targets) {
        if (!running.FindCamera(cam)) {
          r.errors.push_back(path + ": patrol " + p.name + " station " + st.name +
                             " targets camera " + cam + ", which is not running (restart to add cameras)");
        }
      }
    }
  }
  if (r.errors.empty()) r.config = std::move(next);
  return r;
}

}  // namespace icewatch::daemon
