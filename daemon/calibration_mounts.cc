#include "daemon/calibration_mounts.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include "measure/calibration.h"

namespace icewatch::daemon {

std::vector<std::string> ApplyCalibrationMounts(Config* config) {
  std::vector<std::string> problems;
  const std::string& path = config->site.calibration_file;
  if (path.empty()) return problems;
  std::ifstream in(path);
  if (!in) return {"site.calibration_file " + path + ": not readable (run icewatch calibrate)"};
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    const nlohmann::json& cameras = j.at("cameras");
    for (auto& cam : config->cameras) {
      if (!cameras.contains(cam.id)) {
        problems.push_back(path + ": $.cameras." + cam.id + ": missing (mapping kept)");
        continue;
      }
      const measure::CameraCalibration cal =
          measure::CalibrationFromJson(cameras.at(cam.id), path + ": $.cameras." + cam.id);
      cam.mapping.pan_zero_azimuth_deg = cal.mount.pan_zero_azimuth_deg;
      cam.mapping.tilt_offset_deg = cal.mount.tilt_offset_deg;
    }
  } catch (const std::exception& e) {
    problems.push_back(path + ": " + e.what());
  }
  return problems;
}

}  // namespace icewatch::daemon
