#include "drivers/hikvision/isapi_parse.h"

#include <gtest/gtest.h>

#include "drivers/hikvision/isapi_driver.h"

namespace icewatch::drivers::hikvision {
namespace {

TEST(IsapiParse, StatusInTenths) {
  const auto p = ParseIsapiStatus(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?><PTZStatus version=\"2.0\" "
      "xmlns=\"http://www.hikvision.com/ver20/XMLSchema\"><AbsoluteHigh><elevation>125</elevation>"
      "<azimuth>3300</azimuth><absoluteZoom>45</absoluteZoom></AbsoluteHigh></PTZStatus>");
  EXPECT_DOUBLE_EQ(p.elevation_deg, 12.5);
  EXPECT_DOUBLE_EQ(p.azimuth_deg, 330.0);
  ASSERT_TRUE(p.zoom_ratio);
  EXPECT_DOUBLE_EQ(*p.zoom_ratio, 4.5);
  EXPECT_THROW(ParseIsapiStatus("<PTZStatus><AbsoluteHigh><azimuth>1</azimuth></AbsoluteHigh>"
                                "</PTZStatus>"),
               xml::ParseError);
  EXPECT_THROW(ParseIsapiStatus("<ResponseStatus/>"), xml::ParseError);
}

TEST(IsapiParse, PresetsAndResponseStatus) {
  const auto presets = ParseIsapiPresets(
      "<PTZPresetList><PTZPreset><id>1</id><presetName>Shore</presetName></PTZPreset>"
      "<PTZPreset><id>3</id><presetName>Dam</presetName></PTZPreset></PTZPresetList>");
  ASSERT_EQ(presets.size(), 2u);
  EXPECT_EQ(presets[1].id, "3");
  EXPECT_EQ(presets[1].name, "Dam");
  const auto s = ParseIsapiResponseStatus(
      "<ResponseStatus><statusCode>4</statusCode><statusString>Invalid Operation</statusString>"
      "<subStatusCode>notSupport</subStatusCode></ResponseStatus>");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->status_code, 4);
  EXPECT_EQ(s->sub_status_code, "notSupport");
  EXPECT_FALSE(ParseIsapiResponseStatus("<html/>"));
}

TEST(IsapiDriverMapping, WrapsAzimuthIntoThePanRangeAndBack) {
  DriverOptions o;
  o.max_zoom_ratio = 31.0;
  const PtzPosition p = IsapiToPosition({330.0, 12.5, 4.0}, o);
  EXPECT_DOUBLE_EQ(p.pan_deg, -30.0);
  EXPECT_DOUBLE_EQ(p.tilt_deg, 12.5);
  EXPECT_DOUBLE_EQ(p.zoom, 0.1);
  const IsapiPosition back = PositionToIsapi(p, o);
  EXPECT_DOUBLE_EQ(back.azimuth_deg, 330.0);
  EXPECT_NEAR(*back.zoom_ratio, 4.0, 1e-12);
  EXPECT_EQ(BuildIsapiAbsolute(back),
            "<PTZData><AbsoluteHigh><elevation>125</elevation><azimuth>3300</azimuth>"
            "<absoluteZoom>40</absoluteZoom></AbsoluteHigh></PTZData>");
}

}  // namespace
}  // namespace icewatch::drivers::hikvision
