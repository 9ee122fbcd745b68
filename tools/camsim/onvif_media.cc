// ONVIF media service (ver10/media/wsdl): one H.264 profile with a PTZ configuration.
#include <cmath>
#include <cstdio>

#include "tools/camsim/onvif_services.h"

namespace icewatch::camsim {

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.7g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

void CheckProfileToken(const SoapRequest& request) {
  const pugi::xml_node token = ChildByLocal(request.op, "ProfileToken");
  if (token && std::string(token.text().get()) != kProfileToken) {
    throw SoapFault("env:Sender", "ter:NoProfile",
                    std::string("no media profile with token '") + token.text().get() +
                        "' (camsim serves '" + kProfileToken + "')");
  }
}

namespace {

constexpr int kFrameRate = 5;

std::string ProfileXml(const CameraContext& camera, const char* element) {
  const cv::Size size = camera.backend->frame_size();
  const std::string w = std::to_string(size.width), h = std::to_string(size.height);
  return std::string("<") + element + " token=\"" + kProfileToken +
         "\" fixed=\"true\"><tt:Name>mainStream</tt:Name>"
         "<tt:VideoSourceConfiguration token=\"vsc_1\"><tt:Name>VideoSource</tt:Name>"
         "<tt:UseCount>1</tt:UseCount><tt:SourceToken>" +
         kVideoSourceToken + "</tt:SourceToken><tt:Bounds x=\"0\" y=\"0\" width=\"" + w +
         "\" height=\"" + h +
         "\"/></tt:VideoSourceConfiguration>"
         "<tt:VideoEncoderConfiguration token=\"vec_1\"><tt:Name>H264</tt:Name>"
         "<tt:UseCount>1</tt:UseCount><tt:Encoding>H264</tt:Encoding><tt:Resolution><tt:Width>" +
         w + "</tt:Width><tt:Height>" + h +
         "</tt:Height></tt:Resolution><tt:Quality>5</tt:Quality><tt:RateControl>"
         "<tt:FrameRateLimit>" +
         std::to_string(kFrameRate) +
         "</tt:FrameRateLimit><tt:EncodingInterval>1</tt:EncodingInterval>"
         "<tt:BitrateLimit>4096</tt:BitrateLimit></tt:RateControl><tt:H264><tt:GovLength>" +
         std::to_string(2 * kFrameRate) +
         "</tt:GovLength><tt:H264Profile>Baseline</tt:H264Profile></tt:H264><tt:Multicast>"
         "<tt:Address><tt:Type>IPv4</tt:Type><tt:IPv4Address>0.0.0.0</tt:IPv4Address>"
         "</tt:Address><tt:Port>0</tt:Port><tt:TTL>1</tt:TTL><tt:AutoStart>false</tt:AutoStart>"
         "</tt:Multicast><tt:SessionTimeout>PT60S</tt:SessionTimeout>"
         "</tt:VideoEncoderConfiguration>" +
         PtzConfigurationXml(camera, "tt:PTZConfiguration") + "</" + element + ">";
}

std::string MediaUriXml(const char* element, const std::string& uri) {
  return std::string("<") + element + "><trt:MediaUri><tt:Uri>" + XmlEscape(uri) +
         "</tt:Uri><tt:InvalidAfterConnect>false</tt:InvalidAfterConnect>"
         "<tt:InvalidAfterReboot>false</tt:InvalidAfterReboot><tt:Timeout>PT0S</tt:Timeout>"
         "</trt:MediaUri></" +
         element + ">";
}

}  // namespace

std::string HandleMediaOp(const CameraContext& camera, const SoapRequest& request) {
  const std::string& op = request.op_name;
  if (op == "GetProfiles") {
    return "<trt:GetProfilesResponse>" + ProfileXml(camera, "trt:Profiles") +
           "</trt:GetProfilesResponse>";
  }
  if (op == "GetProfile") {
    CheckProfileToken(request);
    return "<trt:GetProfileResponse>" + ProfileXml(camera, "trt:Profile") +
           "</trt:GetProfileResponse>";
  }
  if (op == "GetVideoSources") {
    const cv::Size size = camera.backend->frame_size();
    return std::string("<trt:GetVideoSourcesResponse><trt:VideoSources token=\"") +
           kVideoSourceToken + "\"><tt:Framerate>" + std::to_string(kFrameRate) +
           "</tt:Framerate><tt:Resolution><tt:Width>" + std::to_string(size.width) +
           "</tt:Width><tt:Height>" + std::to_string(size.height) +
           "</tt:Height></tt:Resolution></trt:VideoSources></trt:GetVideoSourcesResponse>";
  }
  if (op == "GetStreamUri") {
    CheckProfileToken(request);
    // Only unicast RTSP (over UDP or TCP interleaved) is served.
    const pugi::xml_node setup = ChildByLocal(request.op, "StreamSetup");
    const std::string stream = ChildText(setup, "Stream", "RTP-Unicast");
    if (stream != "RTP-Unicast") {
      throw SoapFault("env:Sender", "ter:InvalidArgVal",
                      "GetStreamUri: StreamSetup/Stream '" + stream +
                          "' is not supported (camsim serves RTP-Unicast only)");
    }
    return MediaUriXml("trt:GetStreamUriResponse", camera.RtspUri());
  }
  if (op == "GetSnapshotUri") {
    CheckProfileToken(request);
    return MediaUriXml("trt:GetSnapshotUriResponse", camera.HttpBase() + kSnapshotPath);
  }
  throw SoapFault("env:Receiver", "ter:ActionNotSupported",
                  "media service: operation " + op + " is not supported by camsim");
}

}  // namespace icewatch::camsim
