#include "drivers/dahua/dahua_parse.h"

#include <gtest/gtest.h>

namespace icewatch::drivers::dahua {
namespace {

TEST(DahuaParse, StatusWithTheDocumentedMisspelling) {
  const auto s = ParseDahuaStatus(
      "status.Postion[0]=123.4\r\nstatus.Postion[1]=5.6\r\nstatus.Postion[2]=3\r\n"
      "status.MoveStatus=Idle\r\nstatus.ZoomStatus=Idle\r\n");
  EXPECT_DOUBLE_EQ(s.pan_deg, 123.4);
  EXPECT_DOUBLE_EQ(s.tilt_deg, 5.6);
  ASSERT_TRUE(s.zoom);
  EXPECT_DOUBLE_EQ(*s.zoom, 3.0);
  EXPECT_EQ(s.move_status, "Idle");
  EXPECT_DOUBLE_EQ(ParseDahuaStatus("status.Position[0]=1\nstatus.Position[1]=2\n").tilt_deg, 2.0);
}

TEST(DahuaParse, RejectsMissingOrBadFields) {
  EXPECT_THROW(ParseDahuaStatus("status.MoveStatus=Idle\r\n"), xml::ParseError);
  EXPECT_THROW(ParseDahuaStatus("status.Postion[0]=x\nstatus.Postion[1]=1\n"), xml::ParseError);
  EXPECT_THROW(ParseKeyValues("Error\r\nBad Request!\r\n"), xml::ParseError);
}

TEST(DahuaParse, PresetsAndOk) {
  const auto presets = ParseDahuaPresets(
      "presets[0].Index=1\r\npresets[0].Name=Shore\r\npresets[1].Index=4\r\n"
      "presets[1].Name=Dam\r\n");
  ASSERT_EQ(presets.size(), 2u);
  EXPECT_EQ(presets[1].index, "4");
  EXPECT_EQ(presets[0].name, "Shore");
  EXPECT_NO_THROW(ParseDahuaOk("OK\r\n"));
  EXPECT_THROW(ParseDahuaOk("Error\r\nBad Request!\r\n"), xml::ParseError);
}

}  // namespace
}  // namespace icewatch::drivers::dahua
