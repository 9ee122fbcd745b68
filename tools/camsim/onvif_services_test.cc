// ONVIF device/media/PTZ handlers over the kinematic head; ISAPI; faults JSON; envelopes.
#include "tools/camsim/onvif_services.h"

#include <gtest/gtest.h>

#include <chrono>
#include <pugixml.hpp>
#include <thread>

#include "tools/camsim/isapi.h"

namespace icewatch::camsim {
namespace {

class OnvifServices : public ::testing::Test {
 protected:
  OnvifServices() : clock_(Clock::now(), /*scale=*/50.0), head_(Options()) {
    camera_.id = "cam-test";
    camera_.backend = &head_;
    camera_.clock = &clock_;
    camera_.faults = &faults_;
    camera_.presets = &presets_;
    camera_.http_port = 8080;
    camera_.rtsp_port = 8554;
  }
  static KinematicBackend::Options Options() {
    KinematicBackend::Options o;
    o.id = "cam-test";
    o.limits.tilt_min_deg = -5.0;
    o.limits.tilt_max_deg = 90.0;
    return o;
  }
  // Runs op (the Body content) and returns the parsed response envelope.
  pugi::xml_document Call(const std::string& op_xml) {
    SoapRequest request;
    std::string error;
    const std::string text =
        "<e:Envelope xmlns:e='http://www.w3.org/2003/05/soap-envelope'><e:Body>" + op_xml +
        "</e:Body></e:Envelope>";
    EXPECT_TRUE(ParseSoapRequest(text, &request, &error)) << error;
    pugi::xml_document doc;
    const std::string reply = SoapEnvelope(HandleOnvifOp(camera_, request));
    EXPECT_TRUE(doc.load_string(reply.c_str())) << reply;
    return doc;
  }
  // "Op>...</Op>" -> the operation in the PTZ namespace with prefix p (schema types: t).
  static std::string Ptz(const std::string& inner) {
    const std::string name = inner.substr(0, inner.find_first_of(" >/"));
    std::string out = "<p:" + name +
                      " xmlns:p='http://www.onvif.org/ver20/ptz/wsdl' "
                      "xmlns:t='http://www.onvif.org/ver10/schema'" +
                      inner.substr(name.size());
    const size_t close = out.rfind("</" + name + ">");
    if (close != std::string::npos) out.replace(close, name.size() + 3, "</p:" + name + ">");
    return out;
  }
  static pugi::xml_node Find(const pugi::xml_document& doc, const std::string& local) {
    return doc.select_node(("//*[local-name()='" + local + "']").c_str()).node();
  }
  void Wait() { std::this_thread::sleep_for(std::chrono::milliseconds(120)); }  // ~6 s scene

  SceneClock clock_;
  KinematicBackend head_;
  FaultState faults_;
  PresetStore presets_;
  CameraContext camera_;
};

TEST_F(OnvifServices, GetServicesNamesEveryServiceWithItsAddress) {
  const auto doc = Call(
      "<GetServices xmlns='http://www.onvif.org/ver10/device/wsdl'>"
      "<IncludeCapability>true</IncludeCapability></GetServices>");
  std::set<std::string> ns;
  for (const auto& n : doc.select_nodes("//*[local-name()='Service']")) {
    ns.insert(n.node().child("tds:Namespace").text().get());
    EXPECT_EQ(std::string(n.node().child("tds:XAddr").text().get())
                  .rfind("http://127.0.0.1:8080/onvif/", 0),
              0u);
  }
  EXPECT_EQ(ns, (std::set<std::string>{kNsDevice, kNsMedia, kNsPtz}));
}

TEST_F(OnvifServices, ProfilesCarryEncoderAndPtzConfiguration) {
  const auto doc = Call("<GetProfiles xmlns='http://www.onvif.org/ver10/media/wsdl'/>");
  const pugi::xml_node profile = Find(doc, "Profiles");
  EXPECT_STREQ(profile.attribute("token").value(), kProfileToken);
  EXPECT_STREQ(Find(doc, "Encoding").text().get(), "H264");
  EXPECT_STREQ(Find(doc, "Width").text().get(), "640");
  EXPECT_STREQ(Find(doc, "NodeToken").text().get(), kPtzNodeToken);
  const auto uri = Call(
      "<GetStreamUri xmlns='http://www.onvif.org/ver10/media/wsdl'><StreamSetup><Stream "
      "xmlns='http://www.onvif.org/ver10/schema'>RTP-Unicast</Stream></StreamSetup>"
      "<ProfileToken>profile_1</ProfileToken></GetStreamUri>");
  EXPECT_STREQ(Find(uri, "Uri").text().get(), "rtsp://127.0.0.1:8554/cam-test");
}

TEST_F(OnvifServices, NodesAdvertiseGenericAndDegreeSpaces) {
  const auto doc = Call(Ptz("GetNodes/>"));
  std::map<std::string, std::pair<double, double>> y_range;
  for (const auto& n : doc.select_nodes("//*[local-name()='AbsolutePanTiltPositionSpace']")) {
    y_range[n.node().child("tt:URI").text().get()] = {
        n.node().child("tt:YRange").child("tt:Min").text().as_double(),
        n.node().child("tt:YRange").child("tt:Max").text().as_double()};
  }
  const std::string base = "http://www.onvif.org/ver10/tptz/PanTiltSpaces/";
  ASSERT_EQ(y_range.size(), 2u);
  EXPECT_EQ(y_range[base + "PositionGenericSpace"], std::make_pair(-1.0, 1.0));
  EXPECT_EQ(y_range[base + "SphericalPositionSpaceDegrees"], std::make_pair(-5.0, 90.0));
}

TEST_F(OnvifServices, AbsoluteMoveInBothSpacesThenStatusIdle) {
  Call(
      Ptz("AbsoluteMove><p:ProfileToken>profile_1</p:ProfileToken><p:Position>"
          "<t:PanTilt x='0.5' y='0'/><t:Zoom x='0.25'/></p:Position></AbsoluteMove>"));
  auto status = Call(Ptz("GetStatus><p:ProfileToken>profile_1</p:ProfileToken></GetStatus>"));
  EXPECT_STREQ(Find(status, "MoveStatus").child("tt:PanTilt").text().get(), "MOVING");
  Wait();
  status = Call(Ptz("GetStatus><p:ProfileToken>profile_1</p:ProfileToken></GetStatus>"));
  EXPECT_STREQ(Find(status, "MoveStatus").child("tt:PanTilt").text().get(), "IDLE");
  const pugi::xml_node pt = Find(status, "Position").child("tt:PanTilt");
  EXPECT_NEAR(pt.attribute("x").as_double(), 0.5, 1e-6);
  EXPECT_NEAR(pt.attribute("y").as_double(), 0.0, 1e-4);
  EXPECT_NEAR(head_.StateAt(clock_.Now()).reported.tilt_deg, 42.5, 0.01);  // middle of -5..90
  EXPECT_FALSE(std::string(Find(status, "UtcTime").text().get()).empty());

  Call(
      Ptz("AbsoluteMove><p:ProfileToken>profile_1</p:ProfileToken><p:Position><t:PanTilt "
          "x='-20' y='10' space='http://www.onvif.org/ver10/tptz/PanTiltSpaces/"
          "SphericalPositionSpaceDegrees'/></p:Position></AbsoluteMove>"));
  Wait();
  const PtzState s = head_.StateAt(clock_.Now());
  EXPECT_NEAR(s.reported.pan_deg, -20.0, 0.01);
  EXPECT_NEAR(s.reported.tilt_deg, 10.0, 0.01);
  EXPECT_NEAR(s.reported.zoom, 0.25, 0.001);  // zoom left alone
}

TEST_F(OnvifServices, RelativeContinuousAndStop) {
  Call(
      Ptz("RelativeMove><p:ProfileToken>profile_1</p:ProfileToken><p:Translation><t:PanTilt "
          "x='15' y='-2' space='http://www.onvif.org/ver10/tptz/PanTiltSpaces/"
          "SphericalTranslationSpaceDegrees'/></p:Translation></RelativeMove>"));
  Wait();
  EXPECT_NEAR(head_.StateAt(clock_.Now()).reported.pan_deg, 15.0, 0.01);
  EXPECT_NEAR(head_.StateAt(clock_.Now()).reported.tilt_deg, -2.0, 0.01);
  Call(
      Ptz("ContinuousMove><p:ProfileToken>profile_1</p:ProfileToken><p:Velocity>"
          "<t:PanTilt x='0.5' y='0'/></p:Velocity></ContinuousMove>"));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  Call(Ptz("Stop><p:ProfileToken>profile_1</p:ProfileToken></Stop>"));
  const double pan = head_.StateAt(clock_.Now()).reported.pan_deg;
  EXPECT_GT(pan, 15.5);   // it ran
  EXPECT_LT(pan, 179.0);  // and stopped before its limit
  Wait();
  EXPECT_NEAR(head_.StateAt(clock_.Now()).reported.pan_deg, pan, 0.02);
}

TEST_F(OnvifServices, PresetsSetListGotoRemove) {
  Call(
      Ptz("AbsoluteMove><p:ProfileToken>profile_1</p:ProfileToken><p:Position>"
          "<t:PanTilt x='0.1' y='0.1'/></p:Position></AbsoluteMove>"));
  Wait();
  const auto set =
      Call(Ptz("SetPreset><p:ProfileToken>profile_1</p:ProfileToken>"
               "<p:PresetName>dock</p:PresetName></SetPreset>"));
  const std::string token = Find(set, "PresetToken").text().get();
  EXPECT_EQ(token, "1");
  const auto list = Call(Ptz("GetPresets><p:ProfileToken>profile_1</p:ProfileToken></GetPresets>"));
  EXPECT_STREQ(Find(list, "Preset").child("tt:Name").text().get(), "dock");
  Call(
      Ptz("AbsoluteMove><p:ProfileToken>profile_1</p:ProfileToken><p:Position>"
          "<t:PanTilt x='-0.5' y='0.5'/></p:Position></AbsoluteMove>"));
  Wait();
  Call(
      Ptz("GotoPreset><p:ProfileToken>profile_1</p:ProfileToken><p:PresetToken>1"
          "</p:PresetToken></GotoPreset>"));
  Wait();
  EXPECT_NEAR(head_.StateAt(clock_.Now()).reported.pan_deg, 18.0, 0.01);
  Call(
      Ptz("RemovePreset><p:ProfileToken>profile_1</p:ProfileToken><p:PresetToken>1"
          "</p:PresetToken></RemovePreset>"));
  EXPECT_TRUE(presets_.List().empty());
  try {
    Call(
        Ptz("GotoPreset><p:ProfileToken>profile_1</p:ProfileToken><p:PresetToken>1"
            "</p:PresetToken></GotoPreset>"));
    FAIL() << "expected ter:NoToken";
  } catch (const SoapFault& f) {
    EXPECT_EQ(f.code(), "env:Sender");
    EXPECT_EQ(f.subcode(), "ter:NoToken");
  }
}

TEST_F(OnvifServices, StandardFaults) {
  auto fault_of = [&](const std::string& op) -> std::string {
    try {
      Call(op);
    } catch (const SoapFault& f) {
      return f.code() + " " + f.subcode() + " " + std::to_string(f.http_status());
    }
    return "no fault";
  };
  EXPECT_EQ(fault_of(Ptz("SetHomePosition><p:ProfileToken>profile_1</p:ProfileToken>"
                         "</SetHomePosition>")),
            "env:Receiver ter:ActionNotSupported 500");
  EXPECT_EQ(fault_of("<Foo xmlns='urn:nobody'/>"), "env:Receiver ter:ActionNotSupported 500");
  EXPECT_EQ(fault_of(Ptz("GetStatus><p:ProfileToken>nope</p:ProfileToken></GetStatus>")),
            "env:Sender ter:NoProfile 400");
  EXPECT_EQ(fault_of(Ptz("AbsoluteMove><p:ProfileToken>profile_1</p:ProfileToken><p:Position>"
                         "<t:PanTilt x='1.5' y='0'/></p:Position></AbsoluteMove>")),
            "env:Sender ter:InvalidPosition 400");
  EXPECT_EQ(fault_of(Ptz("AbsoluteMove><p:ProfileToken>profile_1</p:ProfileToken><p:Position>"
                         "<t:PanTilt x='abc' y='0'/></p:Position></AbsoluteMove>")),
            "env:Sender ter:InvalidArgVal 400");
}

TEST_F(OnvifServices, RequestsMustBeSoap12Envelopes) {
  SoapRequest request;
  std::string error;
  EXPECT_FALSE(ParseSoapRequest("<a><b>", &request, &error));
  EXPECT_NE(error.find("well-formed"), std::string::npos);
  EXPECT_FALSE(ParseSoapRequest(
      "<s:Envelope xmlns:s='http://schemas.xmlsoap.org/soap/envelope/'><s:Body><X/></s:Body>"
      "</s:Envelope>",
      &request, &error));
  EXPECT_NE(error.find("SOAP 1.2"), std::string::npos) << error;
}

TEST_F(OnvifServices, NamespaceFaultsRenameOrUndeclare) {
  const std::string xml = SoapEnvelope("<tt:X>1</tt:X>");
  const std::string renamed = ApplyNamespaceFault(xml, "renamed");
  EXPECT_NE(renamed.find("<ns4:X>"), std::string::npos);
  EXPECT_NE(renamed.find("xmlns:ns4="), std::string::npos);
  const std::string undeclared = ApplyNamespaceFault(xml, "undeclared");
  EXPECT_NE(undeclared.find("<tx:X>"), std::string::npos);
  EXPECT_EQ(undeclared.find("xmlns:tx"), std::string::npos);
}

TEST_F(OnvifServices, IsapiStatusAbsoluteAndPresets) {
  camera_.zoom_curve_mm = {{0.0, 4.8}, {1.0, 120.0}};
  HttpReply r = HandleIsapi(camera_, "PUT", "/ISAPI/PTZCtrl/channels/1/absolute",
                            "<PTZData><AbsoluteHigh><elevation>125</elevation><azimuth>3500"
                            "</azimuth><absoluteZoom>130</absoluteZoom></AbsoluteHigh></PTZData>");
  EXPECT_EQ(r.status, 200) << r.body;
  Wait();
  const PtzState s = head_.StateAt(clock_.Now());
  EXPECT_NEAR(s.reported.pan_deg, -10.0, 0.01);
  EXPECT_NEAR(s.reported.tilt_deg, 12.5, 0.01);
  EXPECT_NEAR(ZoomRatio(camera_.zoom_curve_mm, s.reported.zoom), 13.0, 0.05);
  r = HandleIsapi(camera_, "GET", "/ISAPI/PTZCtrl/channels/1/status", "");
  EXPECT_NE(r.body.find("<elevation>125</elevation><azimuth>3500</azimuth><absoluteZoom>130"),
            std::string::npos)
      << r.body;
  EXPECT_EQ(HandleIsapi(camera_, "PUT", "/ISAPI/PTZCtrl/channels/1/presets/3",
                        "<PTZPreset><id>3</id><presetName>north</presetName></PTZPreset>")
                .status,
            200);
  r = HandleIsapi(camera_, "GET", "/ISAPI/PTZCtrl/channels/1/presets", "");
  EXPECT_NE(r.body.find("<id>3</id><presetName>north</presetName>"), std::string::npos);
  EXPECT_EQ(HandleIsapi(camera_, "PUT", "/ISAPI/PTZCtrl/channels/1/presets/9/goto", "").status,
            404);
  EXPECT_EQ(HandleIsapi(camera_, "PUT", "/ISAPI/PTZCtrl/channels/1/absolute", "<bad").status, 400);
  r = HandleIsapi(camera_, "GET", "/ISAPI/Streaming/channels/101/picture", "");
  EXPECT_EQ(r.content_type, "image/jpeg");
  EXPECT_EQ(r.body.substr(0, 2), "\xFF\xD8");
}

TEST(Faults, JsonUpdatesNameBadFields) {
  CameraFaults f;
  FaultActions a;
  ApplyFaultsJson(nlohmann::json::parse(R"({"http_500": true, "clock_skew_s": -2.5,
                                            "reboot": true, "reboot_s": 1})"),
                  "$", &f, &a);
  EXPECT_TRUE(f.http_500);
  EXPECT_DOUBLE_EQ(f.clock_skew_s, -2.5);
  EXPECT_TRUE(a.reboot);
  EXPECT_DOUBLE_EQ(a.reboot_s, 1.0);
  try {
    ApplyFaultsJson(nlohmann::json::parse(R"({"timeout": "yes"})"), "file.json: $.cam-west", &f,
                    &a);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("file.json: $.cam-west.timeout"), std::string::npos);
  }
  EXPECT_THROW(ApplyFaultsJson(nlohmann::json::parse(R"({"namespace": "weird"})"), "$", &f, &a),
               std::invalid_argument);
  EXPECT_THROW(ApplyFaultsJson(nlohmann::json::parse(R"({"typo": 1})"), "$", &f, &a),
               std::invalid_argument);
  EXPECT_TRUE(f.http_500);  // a failed update changes nothing
  EXPECT_EQ(FaultsToJson(f).at("clock_skew_s"), -2.5);
}

}  // namespace
}  // namespace icewatch::camsim
