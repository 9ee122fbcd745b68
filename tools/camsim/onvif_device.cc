// ONVIF device service (ver10/device/wsdl): date and time, capabilities, services, identity.
#include <ctime>

#include "tools/camsim/onvif_services.h"

namespace icewatch::camsim {
namespace {

std::string DateTimeXml(Clock::time_point t) {
  const time_t secs = Clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  return "<tt:Time><tt:Hour>" + std::to_string(tm.tm_hour) + "</tt:Hour><tt:Minute>" +
         std::to_string(tm.tm_min) + "</tt:Minute><tt:Second>" + std::to_string(tm.tm_sec) +
         "</tt:Second></tt:Time><tt:Date><tt:Year>" + std::to_string(tm.tm_year + 1900) +
         "</tt:Year><tt:Month>" + std::to_string(tm.tm_mon + 1) + "</tt:Month><tt:Day>" +
         std::to_string(tm.tm_mday) + "</tt:Day></tt:Date>";
}

std::string ServiceXml(const char* ns, const std::string& xaddr, int major, int minor) {
  return std::string("<tds:Service><tds:Namespace>") + ns + "</tds:Namespace><tds:XAddr>" + xaddr +
         "</tds:XAddr><tds:Version><tt:Major>" + std::to_string(major) + "</tt:Major><tt:Minor>" +
         std::to_string(minor) + "</tt:Minor></tds:Version></tds:Service>";
}

}  // namespace

std::string HandleDeviceOp(const CameraContext& camera, const SoapRequest& request) {
  const std::string& op = request.op_name;
  const std::string base = camera.HttpBase();
  if (op == "GetSystemDateAndTime") {
    const std::string utc = DateTimeXml(camera.DeviceNow());
    return "<tds:GetSystemDateAndTimeResponse><tds:SystemDateAndTime>"
           "<tt:DateTimeType>Manual</tt:DateTimeType><tt:DaylightSavings>false"
           "</tt:DaylightSavings><tt:TimeZone><tt:TZ>UTC0</tt:TZ></tt:TimeZone><tt:UTCDateTime>" +
           utc + "</tt:UTCDateTime><tt:LocalDateTime>" + utc +
           "</tt:LocalDateTime></tds:SystemDateAndTime></tds:GetSystemDateAndTimeResponse>";
  }
  if (op == "GetCapabilities") {
    return "<tds:GetCapabilitiesResponse><tds:Capabilities><tt:Device><tt:XAddr>" + base +
           kDevicePath + "</tt:XAddr></tt:Device><tt:Media><tt:XAddr>" + base + kMediaPath +
           "</tt:XAddr><tt:StreamingCapabilities><tt:RTPMulticast>false</tt:RTPMulticast>"
           "<tt:RTP_TCP>true</tt:RTP_TCP><tt:RTP_RTSP_TCP>true</tt:RTP_RTSP_TCP>"
           "</tt:StreamingCapabilities></tt:Media><tt:PTZ><tt:XAddr>" +
           base + kPtzPath +
           "</tt:XAddr></tt:PTZ></tds:Capabilities></tds:GetCapabilitiesResponse>";
  }
  if (op == "GetServices") {
    return "<tds:GetServicesResponse>" + ServiceXml(kNsDevice, base + kDevicePath, 2, 60) +
           ServiceXml(kNsMedia, base + kMediaPath, 2, 60) +
           ServiceXml(kNsPtz, base + kPtzPath, 2, 60) + "</tds:GetServicesResponse>";
  }
  if (op == "GetDeviceInformation") {
    return "<tds:GetDeviceInformationResponse><tds:Manufacturer>icewatch</tds:Manufacturer>"
           "<tds:Model>camsim</tds:Model><tds:FirmwareVersion>" ICEWATCH_VERSION
           "</tds:FirmwareVersion><tds:SerialNumber>" +
           XmlEscape(camera.id) + "</tds:SerialNumber><tds:HardwareId>camsim-" +
           XmlEscape(camera.id) + "</tds:HardwareId></tds:GetDeviceInformationResponse>";
  }
  throw SoapFault("env:Receiver", "ter:ActionNotSupported",
                  "device service: operation " + op + " is not supported by camsim");
}

}  // namespace icewatch::camsim
