#include "drivers/http/url.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace icewatch::drivers::http {
namespace {

TEST(ParseUrl, SplitsSchemeHostPortPath) {
  const Url u = ParseUrl("http://admin:pw@Camera.local:8080/onvif/device_service?x=1");
  EXPECT_EQ(u.scheme, "http");
  EXPECT_EQ(u.userinfo, "admin:pw");
  EXPECT_EQ(u.host, "Camera.local");
  EXPECT_EQ(u.port, 8080);
  EXPECT_EQ(u.path, "/onvif/device_service?x=1");
  EXPECT_EQ(ParseUrl("rtsp://10.0.0.1/stream").EffectivePort(), 554);
  EXPECT_EQ(ParseUrl("http://h").path, "/");
}

TEST(ParseUrl, KeepsFirstOfADoubledPort) {
  const Url u = ParseUrl("http://192.168.1.64:8000:8000/onvif/ptz");
  EXPECT_EQ(u.port, 8000);
  EXPECT_EQ(u.ToString(), "http://192.168.1.64:8000/onvif/ptz");
}

TEST(ParseUrl, RejectsMissingSchemeOrBadPort) {
  EXPECT_THROW(ParseUrl("192.168.1.64/onvif"), std::invalid_argument);
  EXPECT_THROW(ParseUrl("http://host:99999/"), std::invalid_argument);
  EXPECT_THROW(ParseUrl("http:///path"), std::invalid_argument);
}

TEST(RewriteDeviceUrl, ReplacesPrivateAndLoopbackHostsThatDifferFromTheConfiguredOne) {
  const Url configured = ParseUrl("http://203.0.113.7:8081/onvif/device_service");
  EXPECT_EQ(RewriteDeviceUrl("http://192.168.1.64/onvif/Media", configured),
            "http://203.0.113.7:8081/onvif/Media");
  EXPECT_EQ(RewriteDeviceUrl("http://127.0.0.1:80/onvif/PTZ", configured),
            "http://203.0.113.7:8081/onvif/PTZ");
  // RTSP keeps its own port.
  EXPECT_EQ(RewriteDeviceUrl("rtsp://10.1.2.3:554/Streaming/101", configured),
            "rtsp://203.0.113.7:554/Streaming/101");
  // A public, different host is left alone (a real second address).
  EXPECT_EQ(RewriteDeviceUrl("http://198.51.100.2/onvif/Media", configured),
            "http://198.51.100.2/onvif/Media");
}

TEST(RewriteDeviceUrl, FixesADoubledPortOnTheConfiguredHost) {
  const Url configured = ParseUrl("http://127.0.0.1:5000/onvif/device_service");
  EXPECT_EQ(RewriteDeviceUrl("http://127.0.0.1:5000:5000/onvif/ptz", configured),
            "http://127.0.0.1:5000/onvif/ptz");
}

TEST(IsPrivateOrLoopbackHost, Classifies) {
  EXPECT_TRUE(IsPrivateOrLoopbackHost("10.0.0.1"));
  EXPECT_TRUE(IsPrivateOrLoopbackHost("172.20.1.1"));
  EXPECT_FALSE(IsPrivateOrLoopbackHost("172.32.1.1"));
  EXPECT_TRUE(IsPrivateOrLoopbackHost("192.168.0.10"));
  EXPECT_TRUE(IsPrivateOrLoopbackHost("localhost"));
  EXPECT_FALSE(IsPrivateOrLoopbackHost("8.8.8.8"));
  EXPECT_FALSE(IsPrivateOrLoopbackHost("camera.example.org"));
}

}  // namespace
}  // namespace icewatch::drivers::http
