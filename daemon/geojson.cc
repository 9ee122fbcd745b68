#include "daemon/geojson.h"

#include <algorithm>

#include <GeographicLib/LocalCartesian.hpp>

namespace icewatch::daemon {

namespace {
double SignedArea(const EnuRing& r) {
  double twice = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    const auto& a = r[i];
    const auto& b = r[(i + 1) % r.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}
}  // namespace

nlohmann::json BoundaryFeatureCollection(const std::vector<EnuPolygon>& polygons_enu,
                                         const SiteConfig& site,
                                         const nlohmann::json& properties) {
  GeographicLib::LocalCartesian wgs84_from_enu(site.lat_deg, site.lon_deg, site.h_m);
  nlohmann::json features = nlohmann::json::array();
  for (const auto& polygon : polygons_enu) {
    nlohmann::json rings = nlohmann::json::array();
    for (size_t r = 0; r < polygon.size(); ++r) {
      EnuRing ring = polygon[r];
      if (ring.size() < 3) continue;
      const bool want_ccw = r == 0;
      if ((SignedArea(ring) > 0) != want_ccw) std::reverse(ring.begin(), ring.end());
      nlohmann::json coords = nlohmann::json::array();
      for (size_t i = 0; i <= ring.size(); ++i) {
        const auto& p = ring[i % ring.size()];
        double lat = 0, lon = 0, h = 0;
        wgs84_from_enu.Reverse(p.x(), p.y(), site.surface_up_m, lat, lon, h);
        coords.push_back({lon, lat});
      }
      rings.push_back(coords);
    }
    if (rings.empty()) continue;
    features.push_back({{"type", "Feature"},
                        {"geometry", {{"type", "Polygon"}, {"coordinates", rings}}},
                        {"properties", {{"kind", "ice"}}}});
  }
  return {{"type", "FeatureCollection"}, {"features", features}, {"properties", properties}};
}

}  // namespace icewatch::daemon
