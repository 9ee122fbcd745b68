// Dahua PTZ camera over the Dahua HTTP API (CGI, HTTP digest): /cgi-bin/ptz.cgi, snapshot.cgi.
#pragma once

#include <string>
#include <vector>

#include "drivers/camera_connection.h"
#include "drivers/dahua/dahua_parse.h"
#include "drivers/describable.h"
#include "drivers/http/url.h"
#include "drivers/ptz_driver.h"

namespace icewatch::drivers::dahua {

class DahuaDriver : public PtzDriver, public Describable {
 public:
  explicit DahuaDriver(const CameraConnection& connection);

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
  std::string Get(const std::string& path_and_query, const std::string& operation);
  void Control(const std::string& query, const std::string& operation);

  std::string camera_id_;
  DriverOptions options_;
  http::Url base_;
  http::HttpClient http_;
};

}  // namespace icewatch::drivers::dahua
