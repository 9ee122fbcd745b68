// Everything a protocol front-end needs about one served camera: its head, clock, faults,
// presets and the URLs it is reachable at.
#pragma once

#include <chrono>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "tools/camsim/camera_backend.h"
#include "tools/camsim/faults.h"

namespace icewatch::camsim {

struct PresetEntry {
  std::string token;  // "1", "2", ... shared by ONVIF and ISAPI (ISAPI preset ids)
  std::string name;
  PtzPose pose;
};

class PresetStore {
 public:
  static constexpr int kMaxPresets = 64;
  std::vector<PresetEntry> List() const;
  std::optional<PresetEntry> Find(const std::string& token) const;
  // Stores pose under token (a new token when empty); returns the token, or empty when full.
  std::string Set(const std::string& token, const std::string& name, const PtzPose& pose);
  bool Remove(const std::string& token);

 private:
  mutable std::mutex mutex_;
  std::vector<PresetEntry> presets_;
};

struct CameraContext {
  std::string id;
  CameraBackend* backend = nullptr;
  const SceneClock* clock = nullptr;
  FaultState* faults = nullptr;
  PresetStore* presets = nullptr;
  std::string host = "127.0.0.1";
  int http_port = 0;
  int rtsp_port = 0;
  std::string user;
  std::string password;
  double max_wsse_skew_s = 5.0;
  sim::Curve zoom_curve_mm;  // for ISAPI zoom ratios; empty: ratio 1..30 linear in zoom
  int jpeg_quality = 90;

  std::string HttpBase() const { return "http://" + host + ":" + std::to_string(http_port); }
  std::string RtspUri() const {
    return "rtsp://" + host + ":" + std::to_string(rtsp_port) + "/" + id;
  }
  // The device's clock: scene time plus the injected skew.
  Clock::time_point DeviceNow() const {
    return clock->Now() + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(faults->Get().clock_skew_s));
  }
};

}  // namespace icewatch::camsim
