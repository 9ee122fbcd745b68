#include "drivers/onvif/position_space.h"

#include <gtest/gtest.h>

namespace icewatch::drivers::onvif {
namespace {

PtzSpaces Spaces(bool with_degrees) {
  PtzSpaces s;
  s.absolute_pan_tilt.push_back({kGenericPanTiltSpace, {-1, 1}, {-1, 1}});
  if (with_degrees) {
    s.absolute_pan_tilt.push_back(
        {"http://www.onvif.org/ver10/tptz/PanTiltSpaces/SphericalPositionSpaceDegrees",
         {-180, 180},
         {-10, 90}});
  }
  s.absolute_zoom.push_back({kGenericZoomSpace, {0, 1}, {}});
  return s;
}

TEST(PositionSpace, PrefersDegreeSpaces) {
  const SpacePlan plan = PlanSpaces(Spaces(true));
  EXPECT_TRUE(plan.pan_tilt_degrees);
  const PositionMapping mapping;
  const auto s = FromDegrees({-30.0, 12.5, 0.4}, plan, mapping);
  EXPECT_DOUBLE_EQ(s.x, -30.0);
  EXPECT_DOUBLE_EQ(s.y, 12.5);
  EXPECT_DOUBLE_EQ(s.zoom, 0.4);
  // A status in the generic space still maps through the generic range.
  const auto p = ToDegrees(0.5, 0.0, 0.4, kGenericPanTiltSpace, plan, mapping);
  EXPECT_DOUBLE_EQ(p.pan_deg, 90.0);
  EXPECT_DOUBLE_EQ(p.tilt_deg, 0.0);
}

TEST(PositionSpace, MapsGenericSpaceWithRangesAndDirection) {
  const SpacePlan plan = PlanSpaces(Spaces(false));
  EXPECT_FALSE(plan.pan_tilt_degrees);
  PositionMapping mapping;
  mapping.pan_deg = {-170.0, 170.0};
  mapping.tilt_deg = {-10.0, 90.0};
  mapping.tilt_direction = -1;  // generic +1 is up on this head, our tilt is down-positive
  const auto p = ToDegrees(1.0, 1.0, 0.0, "", plan, mapping);
  EXPECT_DOUBLE_EQ(p.pan_deg, 170.0);
  EXPECT_DOUBLE_EQ(p.tilt_deg, -10.0);
  const auto back = FromDegrees({85.0, 40.0, 1.0}, plan, mapping);
  EXPECT_NEAR(back.x, 0.5, 1e-12);
  EXPECT_NEAR(back.y, 0.0, 1e-12);
  const auto again = ToDegrees(back.x, back.y, back.zoom, "", plan, mapping);
  EXPECT_NEAR(again.pan_deg, 85.0, 1e-9);
  EXPECT_NEAR(again.tilt_deg, 40.0, 1e-9);
  // Outside the advertised range is clamped, not sent.
  EXPECT_DOUBLE_EQ(FromDegrees({400.0, 0.0, 0.0}, plan, mapping).x, 1.0);
}

TEST(PositionSpace, MappingCheckNamesTheField) {
  PositionMapping m;
  m.tilt_deg = {5.0, 5.0};
  try {
    m.Check();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tilt_range_deg"), std::string::npos);
  }
}

}  // namespace
}  // namespace icewatch::drivers::onvif
