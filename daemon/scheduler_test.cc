#include "daemon/scheduler.h"

#include <gtest/gtest.h>

namespace icewatch::daemon {
namespace {

Clock::time_point T(const char* iso) { return *ParseIso(iso); }

SiteConfig Site() {
  SiteConfig s;
  s.lat_deg = 41.2;
  s.lon_deg = 116.6;
  return s;
}

TEST(DaemonSchedulerTest, SunElevationMatchesGeometryAtSolsticeNoon) {
  // Winter solstice: the noon sun stands 90 - lat - 23.44 deg high. Search the day's maximum.
  double best = -90;
  Clock::time_point best_t;
  for (int m = 0; m < 24 * 60; ++m) {
    auto t = T("2026-12-21T00:00:00Z") + std::chrono::minutes(m);
    double e = SunElevationDeg(t, 41.2, 116.6);
    if (e > best) {
      best = e;
      best_t = t;
    }
  }
  EXPECT_NEAR(best, 90.0 - 41.2 - 23.44, 0.2);
  // Solar noon at 116.6 E: 12:00 - 116.6/15 h - equation of time (~ +2 min) = ~04:12 UTC.
  EXPECT_NEAR(std::chrono::duration<double>(best_t - T("2026-12-21T04:12:00Z")).count(), 0, 300);
  EXPECT_LT(SunElevationDeg(T("2026-12-21T16:00:00Z"), 41.2, 116.6), -50);  // local midnight
  // Equinox at the equator: nearly overhead at noon.
  EXPECT_GT(SunElevationDeg(T("2026-03-20T12:07:00Z"), 0.0, 0.0), 88.5);
}

TEST(DaemonSchedulerTest, IntervalFromLastRunOrAtOnce) {
  ScheduleConfig s;
  s.interval_s = 600;
  auto now = T("2026-12-05T10:00:00Z");
  EXPECT_EQ(*NextRun(s, Site(), std::nullopt, now), now);
  EXPECT_EQ(*NextRun(s, Site(), T("2026-12-05T09:55:00Z"), now), T("2026-12-05T10:05:00Z"));
  EXPECT_EQ(*NextRun(s, Site(), T("2026-12-05T09:00:00Z"), now), now);  // overdue: now
}

TEST(DaemonSchedulerTest, TimesOfDayWrapToTomorrow) {
  ScheduleConfig s;
  s.times_of_day_min = {6 * 60, 12 * 60 + 30};
  EXPECT_EQ(*NextRun(s, Site(), std::nullopt, T("2026-12-05T10:00:00Z")), T("2026-12-05T12:30:00Z"));
  EXPECT_EQ(*NextRun(s, Site(), std::nullopt, T("2026-12-05T12:30:00Z")), T("2026-12-06T06:00:00Z"));
}

TEST(DaemonSchedulerTest, DaylightOnlySkipsNight) {
  ScheduleConfig s;
  s.interval_s = 3600;
  s.daylight_only = true;
  s.min_sun_elevation_deg = 5;
  // 12:00 UTC is 20:00 local at 116.6 E: night. The next run is after sunrise (~23:30 UTC).
  auto next = NextRun(s, Site(), std::nullopt, T("2026-12-05T12:00:00Z"));
  ASSERT_TRUE(next.has_value());
  EXPECT_GE(SunElevationDeg(*next, 41.2, 116.6), 5.0);
  EXPECT_LT(SunElevationDeg(*next - std::chrono::minutes(1), 41.2, 116.6), 5.0);
  EXPECT_GT(*next, T("2026-12-05T23:00:00Z"));
  EXPECT_LT(*next, T("2026-12-06T02:00:00Z"));
  // Times of day at night are skipped; 03:00 UTC (11:00 local) is kept.
  ScheduleConfig tod;
  tod.times_of_day_min = {15 * 60, 3 * 60};
  tod.daylight_only = true;
  EXPECT_EQ(*NextRun(tod, Site(), std::nullopt, T("2026-12-05T10:00:00Z")), T("2026-12-06T03:00:00Z"));
  // Polar night: nothing within the horizon.
  SiteConfig arctic = Site();
  arctic.lat_deg = 80;
  EXPECT_FALSE(NextRun(s, arctic, std::nullopt, T("2026-12-21T00:00:00Z")).has_value());
}

}  // namespace
}  // namespace icewatch::daemon
