// Georeferencing with GeographicLib (DESIGN.md section 2): WGS84 <-> local ENU, baselines between
// RTK fixes, polygon areas (planar ENU and ellipsoidal cross-check), GeoJSON (RFC 7946).
#pragma once

#include <Eigen/Core>
#include <GeographicLib/LocalCartesian.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace icewatch::measure {

struct Wgs84 {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double h_m = 0.0;  // ellipsoidal height
};

// Throws std::invalid_argument naming `what` if lat/lon are out of range or not finite.
void CheckWgs84(const Wgs84& p, const std::string& what);

// A local ENU frame at a WGS84 origin.
class EnuFrame {
 public:
  explicit EnuFrame(const Wgs84& origin);
  Eigen::Vector3d EnuFromWgs84(const Wgs84& p) const;
  Wgs84 Wgs84FromEnu(const Eigen::Vector3d& point_in_enu) const;
  const Wgs84& origin() const { return origin_; }

 private:
  Wgs84 origin_;
  GeographicLib::LocalCartesian frame_;
};

// Between two RTK fixes: the geodesic on the ellipsoid and the ENU vector at the first fix.
struct Baseline {
  double geodesic_m = 0.0;        // ellipsoidal distance (heights ignored)
  double azimuth_deg = 0.0;       // at the first fix, clockwise from north, [0, 360)
  double back_azimuth_deg = 0.0;  // forward azimuth at the second fix
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();  // second fix in ENU at the first
  double horizontal_m = 0.0;                      // |enu.e, enu.n|
  double slant_m = 0.0;                           // |enu|
};
Baseline BaselineBetween(const Wgs84& first, const Wgs84& second);

using Ring2 = std::vector<Eigen::Vector2d>;  // [e, n] vertices, not closed
using Polygon2 = std::vector<Ring2>;         // exterior then holes

// Shoelace, positive for counter-clockwise rings.
double SignedRingArea(const Ring2& ring);
// |exterior| - sum |holes|, whatever the rings' orientation.
double PolygonAreaEnu(const Polygon2& polygon);
double PolygonsAreaEnu(const std::vector<Polygon2>& polygons);
// The same polygon on the WGS84 ellipsoid (vertices lifted at up = surface_up_m), m^2.
double PolygonAreaEllipsoid(const Polygon2& polygon, const EnuFrame& frame, double surface_up_m);

// GeoJSON geometry (MultiPolygon, [lon, lat]) of ENU polygons: rings closed, exteriors CCW, holes
// CW (RFC 7946 section 3.1.6), coordinates rounded to ~1 mm (1e-8 deg).
nlohmann::json GeoJsonMultiPolygon(const std::vector<Polygon2>& polygons, const EnuFrame& frame,
                                   double surface_up_m);
// A FeatureCollection with one Feature holding the MultiPolygon and the given properties.
nlohmann::json GeoJsonFeatureCollection(const std::vector<Polygon2>& polygons,
                                        const EnuFrame& frame, double surface_up_m,
                                        const nlohmann::json& properties);

}  // namespace icewatch::measure
