#include "measure/georef.h"

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/PolygonArea.hpp>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace icewatch::measure {

void CheckWgs84(const Wgs84& p, const std::string& what) {
  if (!std::isfinite(p.lat_deg) || p.lat_deg < -90.0 || p.lat_deg > 90.0) {
    throw std::invalid_argument(what + ": latitude must be in [-90, 90], got " +
                                std::to_string(p.lat_deg));
  }
  if (!std::isfinite(p.lon_deg) || p.lon_deg < -540.0 || p.lon_deg > 540.0) {
    throw std::invalid_argument(what + ": longitude must be in [-540, 540], got " +
                                std::to_string(p.lon_deg));
  }
  if (!std::isfinite(p.h_m)) throw std::invalid_argument(what + ": height not finite");
}

EnuFrame::EnuFrame(const Wgs84& origin)
    : origin_(origin),
      frame_((CheckWgs84(origin, "ENU origin"), origin.lat_deg), origin.lon_deg, origin.h_m,
             GeographicLib::Geocentric::WGS84()) {}

Eigen::Vector3d EnuFrame::EnuFromWgs84(const Wgs84& p) const {
  double e = 0, n = 0, u = 0;
  frame_.Forward(p.lat_deg, p.lon_deg, p.h_m, e, n, u);
  return {e, n, u};
}

Wgs84 EnuFrame::Wgs84FromEnu(const Eigen::Vector3d& point_in_enu) const {
  Wgs84 p;
  frame_.Reverse(point_in_enu.x(), point_in_enu.y(), point_in_enu.z(), p.lat_deg, p.lon_deg, p.h_m);
  return p;
}

Baseline BaselineBetween(const Wgs84& first, const Wgs84& second) {
  CheckWgs84(first, "first fix");
  CheckWgs84(second, "second fix");
  Baseline b;
  double azi1 = 0, azi2 = 0;
  GeographicLib::Geodesic::WGS84().Inverse(first.lat_deg, first.lon_deg, second.lat_deg,
                                           second.lon_deg, b.geodesic_m, azi1, azi2);
  b.azimuth_deg = azi1 < 0 ? azi1 + 360.0 : azi1;
  b.back_azimuth_deg = azi2 < 0 ? azi2 + 360.0 : azi2;
  b.enu = EnuFrame(first).EnuFromWgs84(second);
  b.horizontal_m = b.enu.head<2>().norm();
  b.slant_m = b.enu.norm();
  return b;
}

double SignedRingArea(const Ring2& ring) {
  const size_t n = ring.size();
  if (n < 3) return 0.0;
  // Relative to the first vertex: keeps precision for rings far from the origin.
  double twice = 0.0;
  const Eigen::Vector2d& o = ring[0];
  for (size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector2d a = ring[i] - o, b = ring[i + 1] - o;
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * twice;
}

double PolygonAreaEnu(const Polygon2& polygon) {
  if (polygon.empty()) return 0.0;
  double area = std::abs(SignedRingArea(polygon[0]));
  for (size_t i = 1; i < polygon.size(); ++i) area -= std::abs(SignedRingArea(polygon[i]));
  return area;
}

double PolygonsAreaEnu(const std::vector<Polygon2>& polygons) {
  double a = 0.0;
  for (const auto& p : polygons) a += PolygonAreaEnu(p);
  return a;
}

namespace {
double RingAreaEllipsoid(const Ring2& ring, const EnuFrame& frame, double surface_up_m) {
  GeographicLib::PolygonArea poly(GeographicLib::Geodesic::WGS84());
  for (const auto& v : ring) {
    const Wgs84 p = frame.Wgs84FromEnu({v.x(), v.y(), surface_up_m});
    poly.AddPoint(p.lat_deg, p.lon_deg);
  }
  double perimeter = 0, area = 0;
  poly.Compute(false, true, perimeter, area);
  return std::abs(area);
}

Ring2 Oriented(const Ring2& ring, bool ccw) {
  Ring2 r = ring;
  if ((SignedRingArea(r) > 0) != ccw) std::reverse(r.begin(), r.end());
  return r;
}

double Round8(double deg) { return std::round(deg * 1e8) / 1e8; }
}  // namespace

double PolygonAreaEllipsoid(const Polygon2& polygon, const EnuFrame& frame, double surface_up_m) {
  if (polygon.empty()) return 0.0;
  double area = RingAreaEllipsoid(polygon[0], frame, surface_up_m);
  for (size_t i = 1; i < polygon.size(); ++i) {
    area -= RingAreaEllipsoid(polygon[i], frame, surface_up_m);
  }
  return area;
}

nlohmann::json GeoJsonMultiPolygon(const std::vector<Polygon2>& polygons, const EnuFrame& frame,
                                   double surface_up_m) {
  nlohmann::json coords = nlohmann::json::array();
  for (const auto& polygon : polygons) {
    nlohmann::json rings = nlohmann::json::array();
    for (size_t k = 0; k < polygon.size(); ++k) {
      if (polygon[k].size() < 3) continue;
      const Ring2 ring = Oriented(polygon[k], k == 0);
      nlohmann::json pts = nlohmann::json::array();
      for (size_t i = 0; i <= ring.size(); ++i) {
        const auto& v = ring[i % ring.size()];
        const Wgs84 p = frame.Wgs84FromEnu({v.x(), v.y(), surface_up_m});
        pts.push_back({Round8(p.lon_deg), Round8(p.lat_deg)});
      }
      rings.push_back(std::move(pts));
    }
    if (!rings.empty()) coords.push_back(std::move(rings));
  }
  return {{"type", "MultiPolygon"}, {"coordinates", std::move(coords)}};
}

nlohmann::json GeoJsonFeatureCollection(const std::vector<Polygon2>& polygons,
                                        const EnuFrame& frame, double surface_up_m,
                                        const nlohmann::json& properties) {
  nlohmann::json feature = {
      {"type", "Feature"},
      {"geometry", GeoJsonMultiPolygon(polygons, frame, surface_up_m)},
      {"properties", properties.is_null() ? nlohmann::json::object() : properties}};
  return {{"type", "FeatureCollection"}, {"features", nlohmann::json::array({feature})}};
}

}  // namespace icewatch::measure
