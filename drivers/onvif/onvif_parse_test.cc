#include "drivers/onvif/onvif_parse.h"

#include <gtest/gtest.h>

namespace icewatch::drivers::onvif {
namespace {

std::string Envelope(const std::string& body) {
  return "<?xml version=\"1.0\"?><env:Envelope "
         "xmlns:env=\"http://www.w3.org/2003/05/soap-envelope\""
         " xmlns:tptz=\"http://www.onvif.org/ver20/ptz/wsdl\" "
         "xmlns:tt=\"http://www.onvif.org/ver10/schema\">"
         "<env:Body>" +
         body + "</env:Body></env:Envelope>";
}

TEST(OnvifParse, StatusWithUndeclaredPrefixAndNoZoomOrMoveStatus) {
  // "ns9" is never declared: pugixml keeps the qualified name and we match local names.
  const auto s = ParsePtzStatus(Envelope(
      "<tptz:GetStatusResponse><ns9:PTZStatus><ns9:Position>"
      "<ns9:PanTilt x=\"0.25\" y=\"-0.5\" space=\"http://www.onvif.org/ver10/tptz/PanTiltSpaces/"
      "PositionGenericSpace\"/></ns9:Position><ns9:UtcTime>2026-12-13T18:22:07Z</ns9:UtcTime>"
      "</ns9:PTZStatus></tptz:GetStatusResponse>"));
  ASSERT_TRUE(s.pan && s.tilt);
  EXPECT_DOUBLE_EQ(*s.pan, 0.25);
  EXPECT_DOUBLE_EQ(*s.tilt, -0.5);
  EXPECT_FALSE(s.zoom);
  EXPECT_TRUE(s.move_pan_tilt.empty());
  ASSERT_TRUE(s.utc_time);
  EXPECT_EQ(Clock::to_time_t(*s.utc_time), 1797186127);
}

TEST(OnvifParse, StatusRejectsNonNumericPosition) {
  EXPECT_THROW(
      ParsePtzStatus(Envelope("<tptz:GetStatusResponse><tt:PTZStatus><tt:Position>"
                              "<tt:PanTilt x=\"abc\" y=\"0\"/></tt:Position></tt:PTZStatus>"
                              "</tptz:GetStatusResponse>")),
      xml::ParseError);
}

TEST(OnvifParse, Soap12FaultWithNestedSubcode) {
  const auto fault = ParseSoapFault(Envelope(
      "<env:Fault><env:Code><env:Value>env:Sender</env:Value><env:Subcode><env:Value>"
      "ter:NotAuthorized</env:Value></env:Subcode></env:Code><env:Reason><env:Text xml:lang=\"en\">"
      "Sender not Authorized</env:Text></env:Reason></env:Fault>"));
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->code, "env:Sender");
  EXPECT_EQ(fault->subcode, "ter:NotAuthorized");
  EXPECT_EQ(fault->reason, "Sender not Authorized");
  EXPECT_TRUE(fault->IsAuth());
}

TEST(OnvifParse, Soap11FaultAndNonFault) {
  const std::string soap11 =
      "<s:Envelope xmlns:s=\"http://schemas.xmlsoap.org/soap/envelope/\"><s:Body><s:Fault>"
      "<faultcode>s:Client</faultcode><faultstring>Action not supported</faultstring></s:Fault>"
      "</s:Body></s:Envelope>";
  const auto fault = ParseSoapFault(soap11);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->code, "s:Client");
  EXPECT_FALSE(fault->IsAuth());
  EXPECT_FALSE(ParseSoapFault(Envelope("<tptz:StopResponse/>")));
  EXPECT_THROW(ParseSoapFault("<html><body>401 Unauthorized</body></html>"), xml::ParseError);
  EXPECT_THROW(ParseSoapFault("not xml at all"), xml::ParseError);
}

TEST(OnvifParse, ProfilesNodesAndUris) {
  const auto profiles = ParseProfiles(Envelope(
      "<trt:GetProfilesResponse xmlns:trt=\"http://www.onvif.org/ver10/media/wsdl\">"
      "<trt:Profiles token=\"sub\"><tt:Name>Sub</tt:Name></trt:Profiles>"
      "<trt:Profiles token=\"main\" fixed=\"true\"><tt:Name>Main</tt:Name>"
      "<tt:VideoEncoderConfiguration token=\"v\"><tt:Encoding>H264</tt:Encoding><tt:Resolution>"
      "<tt:Width>1920</tt:Width><tt:Height>1080</tt:Height></tt:Resolution>"
      "</tt:VideoEncoderConfiguration><tt:PTZConfiguration token=\"ptz0\"><tt:NodeToken>n0"
      "</tt:NodeToken></tt:PTZConfiguration></trt:Profiles></trt:GetProfilesResponse>"));
  ASSERT_EQ(profiles.size(), 2u);
  EXPECT_TRUE(profiles[0].ptz_configuration_token.empty());
  EXPECT_EQ(profiles[1].ptz_configuration_token, "ptz0");
  EXPECT_EQ(profiles[1].width, 1920);
  EXPECT_EQ(profiles[1].ptz_node_token, "n0");

  const auto nodes = ParseNodes(Envelope(
      "<tptz:GetNodesResponse><tptz:PTZNode token=\"n0\"><tt:SupportedPTZSpaces>"
      "<tt:AbsolutePanTiltPositionSpace><tt:URI>u1</tt:URI><tt:XRange><tt:Min>-1</tt:Min><tt:Max>1"
      "</tt:Max></tt:XRange><tt:YRange><tt:Min>-1</tt:Min><tt:Max>1</tt:Max></tt:YRange>"
      "</tt:AbsolutePanTiltPositionSpace></tt:SupportedPTZSpaces></tptz:PTZNode>"
      "</tptz:GetNodesResponse>"));
  ASSERT_EQ(nodes.size(), 1u);
  ASSERT_EQ(nodes[0].spaces.absolute_pan_tilt.size(), 1u);
  EXPECT_EQ(nodes[0].spaces.absolute_pan_tilt[0].uri, "u1");
  EXPECT_TRUE(nodes[0].spaces.absolute_zoom.empty());

  EXPECT_EQ(ParseMediaUri(Envelope("<trt:GetStreamUriResponse><trt:MediaUri><tt:Uri> rtsp://h/s "
                                   "</tt:Uri></trt:MediaUri></trt:GetStreamUriResponse>")),
            "rtsp://h/s");
  EXPECT_THROW(ParseMediaUri(Envelope("<trt:GetStreamUriResponse/>")), xml::ParseError);
}

TEST(OnvifParse, SystemDateAndTime) {
  const auto t = ParseSystemDateAndTime(Envelope(
      "<tds:GetSystemDateAndTimeResponse><tds:SystemDateAndTime><tt:UTCDateTime><tt:Time>"
      "<tt:Hour>18</tt:Hour><tt:Minute>22</tt:Minute><tt:Second>7</tt:Second></tt:Time><tt:Date>"
      "<tt:Year>2026</tt:Year><tt:Month>12</tt:Month><tt:Day>13</tt:Day></tt:Date></tt:UTCDateTime>"
      "</tds:SystemDateAndTime></tds:GetSystemDateAndTimeResponse>"));
  EXPECT_EQ(Clock::to_time_t(t), 1797186127);
  EXPECT_THROW(ParseSystemDateAndTime(Envelope("<tds:GetSystemDateAndTimeResponse/>")),
               xml::ParseError);
}

TEST(OnvifParse, WrongResponseElementNamesWhatWasFound) {
  try {
    ParsePresets(Envelope("<tptz:GetStatusResponse/>"));
    FAIL();
  } catch (const xml::ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("GetStatusResponse"), std::string::npos);
  }
}

}  // namespace
}  // namespace icewatch::drivers::onvif
