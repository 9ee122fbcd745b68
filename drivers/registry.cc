#include "drivers/registry.h"

#include <stdexcept>

#include "drivers/dahua/dahua_driver.h"
#include "drivers/hikvision/isapi_driver.h"
#include "drivers/onvif/onvif_driver.h"

namespace icewatch::drivers {

namespace {

using Factory = std::unique_ptr<PtzDriver> (*)(const CameraConnection&);

struct Entry {
  const char* name;
  const char* description;
  Factory make;
};

template <typename T>
std::unique_ptr<PtzDriver> Make(const CameraConnection& c) {
  return std::make_unique<T>(c);
}

const std::vector<Entry>& Entries() {
  static const std::vector<Entry> entries = {
      {"onvif", "ONVIF Profile S/T over SOAP 1.2 (WS-Security digest, HTTP digest)",
       Make<onvif::OnvifDriver>},
      {"hikvision", "Hikvision ISAPI PTZCtrl (HTTP digest)", Make<hikvision::IsapiDriver>},
      {"dahua", "Dahua HTTP API ptz.cgi / snapshot.cgi (HTTP digest)", Make<dahua::DahuaDriver>},
  };
  return entries;
}

}  // namespace

const std::vector<DriverInfo>& ListDrivers() {
  static const std::vector<DriverInfo> infos = [] {
    std::vector<DriverInfo> out;
    for (const Entry& e : Entries()) {
      // Capabilities are static per driver; a throwaway instance reports them.
      CameraConnection c{"registry", e.name, "http://127.0.0.1", "", "", nlohmann::json::object()};
      out.push_back({e.name, e.description, e.make(c)->capabilities()});
    }
    return out;
  }();
  return infos;
}

std::unique_ptr<PtzDriver> MakePtzDriver(const CameraConnection& connection) {
  std::string known;
  for (const Entry& e : Entries()) {
    if (connection.driver == e.name) return e.make(connection);
    known += (known.empty() ? "" : ", ") + std::string(e.name);
  }
  throw std::invalid_argument("camera '" + connection.camera_id + "': unknown driver '" +
                              connection.driver + "' (known: " + known + ")");
}

}  // namespace icewatch::drivers
