// ENU polygons -> an RFC 7946 FeatureCollection in WGS84 (lon, lat), via GeographicLib.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/config.h"
#include "daemon/station_measurer.h"

namespace icewatch::daemon {

// Rings are closed and exteriors wound counter-clockwise as RFC 7946 asks (holes clockwise).
nlohmann::json BoundaryFeatureCollection(const std::vector<EnuPolygon>& polygons_enu,
                                         const SiteConfig& site, const nlohmann::json& properties);

}  // namespace icewatch::daemon
