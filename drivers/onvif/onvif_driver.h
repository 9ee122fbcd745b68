// ONVIF Profile S/T PTZ camera: device + media + PTZ services over SOAP 1.2.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "drivers/camera_connection.h"
#include "drivers/describable.h"
#include "drivers/http/url.h"
#include "drivers/onvif/onvif_parse.h"
#include "drivers/onvif/position_space.h"
#include "drivers/onvif/soap_client.h"
#include "drivers/ptz_driver.h"

namespace icewatch::drivers::onvif {

class OnvifDriver : public PtzDriver, public Describable {
 public:
  // Throws std::invalid_argument for a bad URL or bad options.
  explicit OnvifDriver(const CameraConnection& connection);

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

  std::chrono::milliseconds clock_offset() const { return soap_.clock_offset(); }
  const std::map<std::string, std::string>& xaddrs() const { return xaddrs_; }

 private:
  std::string Call(const std::string& ns, const std::string& operation, const std::string& inner,
                   bool authenticate = true);
  void RequireConnected(const std::string& operation);
  std::string SpeedXml(double speed) const;
  PtzPosition ToDegreesChecked(const OnvifPtzStatus& s, const std::string& operation) const;

  std::string camera_id_;
  DriverOptions options_;
  http::Url device_url_;
  http::HttpClient http_;
  SoapClient soap_;

  mutable std::mutex mutex_;
  bool connected_ = false;
  std::map<std::string, std::string> xaddrs_;  // namespace -> usable URL
  bool used_capabilities_fallback_ = false;
  std::optional<DeviceInformation> device_info_;
  std::vector<MediaProfile> profiles_;
  MediaProfile profile_;
  std::vector<PtzNode> nodes_;
  SpacePlan plan_;
  std::string stream_uri_, snapshot_uri_;
  std::optional<double> last_zoom_;
};

}  // namespace icewatch::drivers::onvif
