#include "daemon/scheduler.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace icewatch::daemon {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr auto kHorizon = std::chrono::hours(48);
constexpr auto kStep = std::chrono::minutes(1);

bool Daylight(const ScheduleConfig& s, const SiteConfig& site, Clock::time_point t) {
  return !s.daylight_only ||
         SunElevationDeg(t, site.lat_deg, site.lon_deg) >= s.min_sun_elevation_deg;
}

// The first UTC time-of-day slot strictly after t.
std::optional<Clock::time_point> NextTimeOfDay(const std::vector<int>& minutes,
                                               Clock::time_point t) {
  if (minutes.empty()) return std::nullopt;
  using std::chrono::duration_cast;
  auto day = std::chrono::floor<std::chrono::days>(t);
  std::optional<Clock::time_point> best;
  for (int d = 0; d <= 1; ++d) {
    for (int m : minutes) {
      Clock::time_point slot = day + std::chrono::days(d) + std::chrono::minutes(m);
      if (slot > t && (!best || slot < *best)) best = slot;
    }
  }
  return best;
}

}  // namespace

double SunElevationDeg(Clock::time_point t, double lat_deg, double lon_deg) {
  const double unix_s = std::chrono::duration<double>(t.time_since_epoch()).count();
  const double n = unix_s / 86400.0 + 2440587.5 - 2451545.0;  // days since J2000.0
  const double mean_lon = std::fmod(280.460 + 0.9856474 * n, 360.0);
  const double anomaly = std::fmod(357.528 + 0.9856003 * n, 360.0) * kDeg;
  const double ecl_lon = (mean_lon + 1.915 * std::sin(anomaly) + 0.020 * std::sin(2 * anomaly)) * kDeg;
  const double obliquity = (23.439 - 0.0000004 * n) * kDeg;
  const double ra = std::atan2(std::cos(obliquity) * std::sin(ecl_lon), std::cos(ecl_lon));
  const double dec = std::asin(std::sin(obliquity) * std::sin(ecl_lon));
  const double gmst_h = std::fmod(18.697374558 + 24.06570982441908 * n, 24.0);
  const double hour_angle = (gmst_h * 15.0 + lon_deg) * kDeg - ra;
  const double lat = lat_deg * kDeg;
  const double sin_el =
      std::sin(lat) * std::sin(dec) + std::cos(lat) * std::cos(dec) * std::cos(hour_angle);
  return std::asin(std::clamp(sin_el, -1.0, 1.0)) / kDeg;
}

std::optional<Clock::time_point> NextRun(const ScheduleConfig& s, const SiteConfig& site,
                                         std::optional<Clock::time_point> last_run,
                                         Clock::time_point after) {
  const Clock::time_point limit = after + kHorizon;
  std::optional<Clock::time_point> best;
  if (s.interval_s) {
    auto interval = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(*s.interval_s));
    Clock::time_point t = last_run ? std::max(*last_run + interval, after) : after;
    while (t <= limit && !Daylight(s, site, t)) t += kStep;
    if (t <= limit) best = t;
  }
  Clock::time_point from = after;
  while (auto slot = NextTimeOfDay(s.times_of_day_min, from)) {
    if (*slot > limit || (best && *slot >= *best)) break;
    if (Daylight(s, site, *slot)) {
      best = slot;
      break;
    }
    from = *slot;
  }
  return best;
}

nlohmann::json ScheduleJson(const ScheduleConfig& s) {
  nlohmann::json j;
  j["interval_s"] = s.interval_s ? nlohmann::json(*s.interval_s) : nlohmann::json(nullptr);
  nlohmann::json tod = nlohmann::json::array();
  for (int m : s.times_of_day_min) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%02d:%02d", (m / 60) % 24, m % 60);
    tod.push_back(buf);
  }
  j["times_of_day"] = tod;
  j["daylight_only"] = s.daylight_only;
  if (s.daylight_only) j["min_sun_elevation_deg"] = s.min_sun_elevation_deg;
  return j;
}

}  // namespace icewatch::daemon
