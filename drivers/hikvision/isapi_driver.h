// Hikvision ISAPI PTZ camera (HTTP digest): /ISAPI/PTZCtrl/channels/<n>/...
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include "drivers/camera_connection.h"
#include "drivers/describable.h"
#include "drivers/hikvision/isapi_parse.h"
#include "drivers/http/url.h"
#include "drivers/ptz_driver.h"

namespace icewatch::drivers::hikvision {

class IsapiDriver : public PtzDriver, public Describable {
 public:
  explicit IsapiDriver(const CameraConnection& connection);

  const std::string& camera_id() const override { return camera_id_; }
  Capabilities capabilities() const override;
  void Connect() override;
  PtzStatus GetStatus() override;
  void AbsoluteMove(const PtzPosition& target, double speed) override;
  void Stop() override;
  std::vector<Preset> GetPresets() override;
  void GotoPreset(const std::string& token, double speed) override;
  std::string SetPreset(const std::string& name) override;
  std::string StreamUri() override;
  std::string SnapshotUri() override;
  nlohmann::json Describe() const override;

 private:
  std::string Request(const std::string& method, const std::string& path,
                      const std::string& operation, const std::string& body = {});
  std::string PtzPath(const std::string& tail) const;

  std::string camera_id_;
  DriverOptions options_;
  http::Url base_;
  http::HttpClient http_;
  mutable std::mutex mutex_;
  bool connected_ = false;
  std::string model_, firmware_, device_name_;
};

// Degrees <-> ISAPI azimuth/elevation with the per-camera direction and pan range (exposed for
// tests): azimuth 0..360 is wrapped into the configured pan range.
PtzPosition IsapiToPosition(const IsapiPosition& p, const DriverOptions& options);
IsapiPosition PositionToIsapi(const PtzPosition& p, const DriverOptions& options);

}  // namespace icewatch::drivers::hikvision
