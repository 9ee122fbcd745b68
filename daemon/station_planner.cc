#include "daemon/station_planner.h"

#include <cmath>
#include <stdexcept>

namespace icewatch::daemon {

namespace {

constexpr double kRad = 180.0 / M_PI;
constexpr double kInset = 0.35;  // share of the way from the shore to the centroid

double Wrap180(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

// The zoom (0..1) whose focal length is focal_mm, clamped to the lens range.
double ZoomForFocal(const LensConfig& lens, double focal_mm) {
  const auto& c = lens.zoom_curve_mm;
  if (focal_mm <= c.front().second) return c.front().first;
  for (size_t i = 1; i < c.size(); ++i) {
    if (focal_mm <= c[i].second) {
      double f = (focal_mm - c[i - 1].second) / (c[i].second - c[i - 1].second);
      return c[i - 1].first + f * (c[i].first - c[i - 1].first);
    }
  }
  return c.back().first;
}

double Swing(const drivers::PtzPosition& a, const drivers::PtzPosition& b) {
  return std::max(std::abs(Wrap180(a.pan_deg - b.pan_deg)), std::abs(a.tilt_deg - b.tilt_deg));
}

}  // namespace

std::vector<StationConfig> GenerateStations(const SiteConfig& site,
                                            const std::vector<CameraConfig>& cameras,
                                            double gsd_m, int max_stations) {
  const auto& ring = site.shoreline_enu;
  if (ring.size() < 3 || cameras.empty()) {
    throw std::invalid_argument("generate stations: needs a shoreline and at least one camera");
  }
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : ring) centroid += p;
  centroid /= static_cast<double>(ring.size());
  std::vector<Eigen::Vector2d> inset;
  for (const auto& p : ring) inset.push_back(p + kInset * (centroid - p));
  double perimeter = 0;
  for (size_t i = 0; i < inset.size(); ++i) perimeter += (inset[(i + 1) % inset.size()] - inset[i]).norm();
  int min_width_px = cameras.front().lens.width_px;
  for (const auto& c : cameras) min_width_px = std::min(min_width_px, c.lens.width_px);
  const double spacing = std::max(perimeter / max_stations, 0.8 * min_width_px * gsd_m);
  const int count = std::max(1, static_cast<int>(std::ceil(perimeter / spacing)));

  std::vector<StationConfig> stations;
  for (int k = 0; k < count; ++k) {
    // The point at arc length k * perimeter / count along the inset ring.
    double s = k * perimeter / count;
    Eigen::Vector2d point = inset[0];
    for (size_t i = 0; i < inset.size(); ++i) {
      const Eigen::Vector2d& a = inset[i];
      const Eigen::Vector2d& b = inset[(i + 1) % inset.size()];
      double len = (b - a).norm();
      if (s <= len) {
        point = a + (len > 0 ? s / len : 0.0) * (b - a);
        break;
      }
      s -= len;
    }
    StationConfig st;
    st.name = "gen-" + std::to_string(k + 1);
    for (const auto& cam : cameras) {
      const Eigen::Vector2d d = point - cam.position_enu.head<2>();
      const double height = cam.position_enu.z() - site.surface_up_m;
      const double ground = d.norm();
      const double azimuth = std::atan2(d.x(), d.y()) * kRad;
      const double depression = std::atan2(height, ground) * kRad;
      const double range = std::hypot(ground, height);
      const double focal_mm = range * cam.lens.pixel_um * 1e-3 / gsd_m;
      StationTarget t;
      t.position = drivers::PtzPosition{Wrap180(azimuth - cam.mapping.pan_zero_azimuth_deg),
                                        depression - cam.mapping.tilt_offset_deg,
                                        ZoomForFocal(cam.lens, focal_mm)};
      st.targets[cam.id] = t;
    }
    stations.push_back(st);
  }
  return stations;
}

std::vector<StationConfig> OrderStations(
    const std::vector<StationConfig>& stations,
    const std::map<std::string, drivers::PtzPosition>& start_positions) {
  std::vector<StationConfig> rest = stations, out;
  std::map<std::string, drivers::PtzPosition> at = start_positions;
  while (!rest.empty()) {
    size_t best = 0;
    double best_cost = 1e18;
    for (size_t i = 0; i < rest.size(); ++i) {
      double cost = 0;
      for (const auto& [cam, target] : rest[i].targets) {
        auto it = at.find(cam);
        if (target.position && it != at.end()) cost = std::max(cost, Swing(it->second, *target.position));
      }
      if (cost < best_cost - 1e-9) {
        best_cost = cost;
        best = i;
      }
    }
    for (const auto& [cam, target] : rest[best].targets) {
      if (target.position) at[cam] = *target.position;
    }
    out.push_back(rest[best]);
    rest.erase(rest.begin() + static_cast<long>(best));
  }
  return out;
}

}  // namespace icewatch::daemon
