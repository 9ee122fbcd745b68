// When patrols run: intervals and/or UTC times of day, optionally only while the sun stands at
// least min_sun_elevation_deg above the horizon at the site (computed here, no ephemeris files).
#pragma once

#include <optional>

#include "daemon/config.h"
#include "daemon/time_util.h"

namespace icewatch::daemon {

// The sun's apparent elevation (degrees, without refraction) at a WGS84 position. A low-precision
// solar position (Astronomical Almanac's, good to ~0.01 deg for 1950-2050): plenty to decide
// whether frames will be lit.
double SunElevationDeg(Clock::time_point t, double lat_deg, double lon_deg);

// The next run strictly after `after` (and, for an interval, no sooner than last_run + interval;
// without a previous run an interval schedule is due at once, i.e. at `after`). nullopt if no run
// falls within the search horizon (two days: e.g. polar night with daylight_only).
std::optional<Clock::time_point> NextRun(const ScheduleConfig& schedule, const SiteConfig& site,
                                         std::optional<Clock::time_point> last_run,
                                         Clock::time_point after);

// The schedule as the API shows it.
nlohmann::json ScheduleJson(const ScheduleConfig& schedule);

}  // namespace icewatch::daemon
