#include "tools/camsim/camera_context.h"

#include <algorithm>

namespace icewatch::camsim {

std::vector<PresetEntry> PresetStore::List() const {
  std::lock_guard lock(mutex_);
  return presets_;
}

std::optional<PresetEntry> PresetStore::Find(const std::string& token) const {
  std::lock_guard lock(mutex_);
  for (const auto& p : presets_) {
    if (p.token == token) return p;
  }
  return std::nullopt;
}

std::string PresetStore::Set(const std::string& token, const std::string& name,
                             const PtzPose& pose) {
  std::lock_guard lock(mutex_);
  for (auto& p : presets_) {
    if (p.token == token) {
      if (!name.empty()) p.name = name;
      p.pose = pose;
      return p.token;
    }
  }
  if (static_cast<int>(presets_.size()) >= kMaxPresets) return {};
  std::string t = token;
  if (t.empty()) {
    for (int i = 1;; ++i) {  // the lowest free number, as ISAPI preset ids
      t = std::to_string(i);
      if (std::none_of(presets_.begin(), presets_.end(),
                       [&](const PresetEntry& p) { return p.token == t; })) {
        break;
      }
    }
  }
  presets_.push_back({t, name.empty() ? "preset " + t : name, pose});
  return t;
}

bool PresetStore::Remove(const std::string& token) {
  std::lock_guard lock(mutex_);
  const auto it = std::remove_if(presets_.begin(), presets_.end(),
                                 [&](const PresetEntry& p) { return p.token == token; });
  const bool found = it != presets_.end();
  presets_.erase(it, presets_.end());
  return found;
}

}  // namespace icewatch::camsim
