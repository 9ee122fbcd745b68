// icewatch geo enu|wgs84|baseline: WGS84 <-> local ENU and RTK baselines, for installers.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "measure/georef.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {
namespace {

using tools::UsageError;

constexpr const char* kHelp =
    R"(usage: icewatch geo enu --lat D --lon D --h M --origin-lat D --origin-lon D --origin-h M
       icewatch geo wgs84 --e M --n M --u M --origin-lat D --origin-lon D --origin-h M
       icewatch geo baseline --lat1 D --lon1 D --h1 M --lat2 D --lon2 D --h2 M

enu: a WGS84 point (degrees, ellipsoidal height in metres) in the local ENU frame at the origin.
wgs84: the inverse. baseline: geodesic length and azimuth (degrees clockwise from north) from
the first fix to the second, and the second fix in ENU at the first. GeographicLib, WGS84.
Output JSON on stdout.
)";

measure::Wgs84 ReadPoint(const tools::Args& a, const std::string& lat, const std::string& lon,
                         const std::string& h) {
  measure::Wgs84 p{a.Num(lat), a.Num(lon), a.Num(h)};
  if (p.lat_deg < -90.0 || p.lat_deg > 90.0) {
    throw UsageError("--" + lat + ": latitude must be in [-90, 90], got " + a.Str(lat));
  }
  if (p.lon_deg < -180.0 || p.lon_deg > 360.0) {
    throw UsageError("--" + lon + ": longitude must be in [-180, 360], got " + a.Str(lon));
  }
  return p;
}

// Rounds to a decimal unit (1e-4 ...) so that JSON shows the short decimal form.
double Round(double v, double unit) {
  const double scale = std::round(1.0 / unit);
  return std::round(v * scale) / scale;
}

nlohmann::json PointJson(const measure::Wgs84& p) {
  return {{"lat", Round(p.lat_deg, 1e-10)},
          {"lon", Round(p.lon_deg, 1e-10)},
          {"h", Round(p.h_m, 1e-5)}};
}

nlohmann::json EnuJson(const Eigen::Vector3d& v) {
  return {{"e", Round(v.x(), 1e-5)}, {"n", Round(v.y(), 1e-5)}, {"u", Round(v.z(), 1e-5)}};
}

}  // namespace

int RunGeo(const Argv& args) {
  const tools::Args a(args, {});
  if (a.HelpRequested()) {
    std::printf("%s", kHelp);
    return 0;
  }
  if (a.positional().size() > 1) {
    throw UsageError("unexpected argument '" + a.positional()[1] + "'");
  }
  if (a.positional().empty()) {
    throw UsageError("expected one mode, 'enu', 'wgs84' or 'baseline' (icewatch geo --help)");
  }
  const std::string& mode = a.positional()[0];
  nlohmann::json out;
  if (mode == "enu" || mode == "wgs84") {
    const bool to_enu = mode == "enu";
    if (to_enu) {
      a.RejectUnknown({"lat", "lon", "h", "origin-lat", "origin-lon", "origin-h"});
    } else {
      a.RejectUnknown({"e", "n", "u", "origin-lat", "origin-lon", "origin-h"});
    }
    const measure::Wgs84 origin = ReadPoint(a, "origin-lat", "origin-lon", "origin-h");
    const measure::EnuFrame frame(origin);
    out["origin"] = PointJson(origin);
    if (to_enu) {
      const measure::Wgs84 p = ReadPoint(a, "lat", "lon", "h");
      out["wgs84"] = PointJson(p);
      out["enu"] = EnuJson(frame.EnuFromWgs84(p));
    } else {
      const Eigen::Vector3d enu(a.Num("e"), a.Num("n"), a.Num("u"));
      out["enu"] = EnuJson(enu);
      out["wgs84"] = PointJson(frame.Wgs84FromEnu(enu));
    }
  } else if (mode == "baseline") {
    a.RejectUnknown({"lat1", "lon1", "h1", "lat2", "lon2", "h2"});
    const measure::Wgs84 p1 = ReadPoint(a, "lat1", "lon1", "h1");
    const measure::Wgs84 p2 = ReadPoint(a, "lat2", "lon2", "h2");
    const measure::Baseline b = measure::BaselineBetween(p1, p2);
    out = {{"first", PointJson(p1)},
           {"second", PointJson(p2)},
           {"geodesic_m", Round(b.geodesic_m, 1e-5)},
           {"azimuth_deg", Round(b.azimuth_deg, 1e-7)},
           {"back_azimuth_deg", Round(b.back_azimuth_deg, 1e-7)},
           {"horizontal_m", Round(b.horizontal_m, 1e-5)},
           {"slant_m", Round(b.slant_m, 1e-5)},
           {"enu_of_second_at_first", EnuJson(b.enu)}};
  } else {
    throw UsageError("unknown mode '" + mode + "': expected 'enu', 'wgs84' or 'baseline'");
  }
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace icewatch::cli
