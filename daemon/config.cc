#include "daemon/config.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <GeographicLib/LocalCartesian.hpp>

#include "drivers/camera_connection.h"

namespace icewatch::daemon {

namespace {

using Json = nlohmann::json;
namespace fs = std::filesystem;

std::string Resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty() || fs::path(p).is_absolute() || base_dir.empty()) return p;
  return (fs::path(base_dir) / p).lexically_normal().string();
}

// "${NAME}" in a path is replaced by the environment variable (systemd sets STATE_DIRECTORY,
// CONFIGURATION_DIRECTORY and CREDENTIALS_DIRECTORY); then relative paths resolve against base.
std::string PathValue(JsonChecker& c, const Json& j, const std::string& p, const std::string& key,
                      bool required, const std::string& base) {
  std::optional<std::string> v = c.String(j, p, key, required);
  if (!v) return {};
  std::string out;
  for (size_t i = 0; i < v->size();) {
    if (v->compare(i, 2, "${") == 0) {
      size_t end = v->find('}', i);
      if (end == std::string::npos) {
        c.Add(Join(p, key), Json(*v), "a path with balanced ${NAME}");
        return {};
      }
      std::string name = v->substr(i + 2, end - i - 2);
      const char* value = std::getenv(name.c_str());
      if (value == nullptr) {
        c.Add(Join(p, key), Json(*v), "a path whose ${" + name + "} is set in the environment");
        return {};
      }
      out += value;
      i = end + 1;
    } else {
      out += (*v)[i++];
    }
  }
  return Resolve(base, out);
}

double RingArea(const std::vector<Eigen::Vector2d>& ring) {
  double twice = 0.0;
  for (size_t i = 0; i < ring.size(); ++i) {
    const auto& a = ring[i];
    const auto& b = ring[(i + 1) % ring.size()];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}

std::optional<int> ParseTimeOfDay(const std::string& s) {
  int h = 0, m = 0;
  char colon = 0;
  std::istringstream in(s);
  if (s.size() != 5 || !(in >> h >> colon >> m) || colon != ':' || h < 0 || h > 23 || m < 0 ||
      m > 59) {
    return std::nullopt;
  }
  return h * 60 + m;
}

void ParseSite(JsonChecker& c, const Json& j, const std::string& p, const std::string& base,
               SiteConfig* site) {
  c.RejectUnknown(j, p, {"origin", "surface", "shoreline_enu", "reservoir_area_m2", "gcps",
                         "calibration_file"});
  if (const Json* o = c.Object(j, p, "origin", true)) {
    const std::string op = Join(p, "origin");
    c.RejectUnknown(*o, op, {"lat_deg", "lon_deg", "h_m"});
    site->lat_deg = c.Number(*o, op, "lat_deg", true, -90, 90).value_or(0);
    site->lon_deg = c.Number(*o, op, "lon_deg", true, -180, 180).value_or(0);
    site->h_m = c.Number(*o, op, "h_m", true, -500, 9000).value_or(0);
  }
  if (const Json* s = c.Object(j, p, "surface", true)) {
    const std::string sp = Join(p, "surface");
    c.RejectUnknown(*s, sp, {"up_m", "source", "file"});
    site->surface_up_m = c.Number(*s, sp, "up_m", true, -1000, 1000).value_or(0);
    site->surface_source = c.OneOf(*s, sp, "source", false, {"fixed", "file"}).value_or("fixed");
    if (site->surface_source == "file") {
      site->surface_file = PathValue(c, *s, sp, "file", true, base);
    }
  }
  if (const Json* ring = c.Array(j, p, "shoreline_enu", true, 3)) {
    const std::string rp = Join(p, "shoreline_enu");
    for (size_t i = 0; i < ring->size(); ++i) {
      if (auto v = c.NumberArray((*ring)[i], Join(rp, i), 2)) {
        site->shoreline_enu.emplace_back((*v)[0], (*v)[1]);
      }
    }
    if (site->shoreline_enu.size() == ring->size()) {
      double area = RingArea(site->shoreline_enu);
      if (area <= 0) {
        c.Add(rp, "a ring of signed area " + std::to_string(area) + " m2",
              "a counter-clockwise ring (positive area)");
      }
      site->reservoir_area_m2 = std::abs(area);
    }
  }
  if (auto a = c.Number(j, p, "reservoir_area_m2", false, 1, 1e9)) site->reservoir_area_m2 = *a;
  if (const Json* gcps = c.Array(j, p, "gcps", false)) {
    for (size_t i = 0; i < gcps->size(); ++i) {
      const std::string gp = Join(Join(p, "gcps"), i);
      const Json& g = (*gcps)[i];
      if (!g.is_object()) {
        c.Add(gp, g, "an object {id, enu}");
        continue;
      }
      c.RejectUnknown(g, gp, {"id", "enu"});
      GcpConfig gcp;
      gcp.id = c.String(g, gp, "id", true).value_or("");
      if (const Json* e = c.Member(g, gp, "enu", true)) {
        if (auto v = c.NumberArray(*e, Join(gp, "enu"), 3)) gcp.enu = {(*v)[0], (*v)[1], (*v)[2]};
      }
      site->gcps.push_back(gcp);
    }
  }
  site->calibration_file = PathValue(c, j, p, "calibration_file", false, base);
}

void ParseCamera(JsonChecker& c, const Json& j, const std::string& p, const std::string& base,
                 const SiteConfig& site, CameraConfig* cam) {
  c.RejectUnknown(j, p, {"id", "driver", "url", "stream_url", "profile", "username", "password",
                         "password_file", "credential", "position", "lens", "mapping",
                         "timeouts", "driver_options"});
  cam->id = c.String(j, p, "id", true).value_or("");
  cam->driver = c.OneOf(j, p, "driver", true, {"onvif", "hikvision", "dahua", "sim", "fake"})
                    .value_or("");
  cam->url = c.String(j, p, "url", cam->driver != "fake").value_or("");
  cam->stream_url = c.String(j, p, "stream_url", false).value_or("");
  cam->profile = c.String(j, p, "profile", false, true).value_or("");
  cam->username = c.String(j, p, "username", false, true).value_or("");
  if (j.contains("password")) {
    // Never echo the value: it is a secret.
    c.Add(Join(p, "password"), std::string("<redacted>"),
          "no inline password: use password_file or credential");
  }
  cam->password_file = PathValue(c, j, p, "password_file", false, base);
  cam->credential = c.String(j, p, "credential", false).value_or("");
  if (!cam->password_file.empty() && !cam->credential.empty()) {
    c.Add(Join(p, "credential"), Json(cam->credential),
          "either password_file or credential, not both");
  }
  if (const Json* opts = c.Object(j, p, "driver_options", false)) {
    cam->driver_options = *opts;
    if (cam->driver != "fake" && cam->driver != "sim" && !cam->driver.empty()) {
      drivers::CameraConnection conn{cam->id, cam->driver, cam->url, "", "", *opts};
      try {
        drivers::ParseDriverOptions(conn);
      } catch (const std::exception& e) {
        c.Add(Join(p, "driver_options"), *opts, std::string("valid driver options: ") + e.what());
      }
    }
  }
  if (const Json* pos = c.Object(j, p, "position", true)) {
    const std::string pp = Join(p, "position");
    c.RejectUnknown(*pos, pp, {"enu", "wgs84"});
    const bool has_enu = pos->contains("enu"), has_geo = pos->contains("wgs84");
    if (has_enu == has_geo) {
      c.Add(pp, *pos, "exactly one of {\"enu\": [e, n, u]} or {\"wgs84\": {lat_deg, lon_deg, h_m}}");
    } else if (has_enu) {
      if (auto v = c.NumberArray((*pos)["enu"], Join(pp, "enu"), 3)) {
        cam->position_enu = {(*v)[0], (*v)[1], (*v)[2]};
      }
    } else if (const Json* g = c.Object(*pos, pp, "wgs84", true)) {
      const std::string gp = Join(pp, "wgs84");
      c.RejectUnknown(*g, gp, {"lat_deg", "lon_deg", "h_m"});
      auto lat = c.Number(*g, gp, "lat_deg", true, -90, 90);
      auto lon = c.Number(*g, gp, "lon_deg", true, -180, 180);
      auto h = c.Number(*g, gp, "h_m", true, -500, 9000);
      if (lat && lon && h) {
        GeographicLib::LocalCartesian enu_from_wgs84(site.lat_deg, site.lon_deg, site.h_m);
        double e = 0, n = 0, u = 0;
        enu_from_wgs84.Forward(*lat, *lon, *h, e, n, u);
        cam->position_enu = {e, n, u};
        if (cam->position_enu.head<2>().norm() > 50000) {
          c.Add(gp, *g, "a position within 50 km of site.origin");
        }
      }
    }
  }
  if (const Json* lens = c.Object(j, p, "lens", true)) {
    const std::string lp = Join(p, "lens");
    c.RejectUnknown(*lens, lp, {"width_px", "height_px", "pixel_um", "zoom_curve_mm", "k1", "k2"});
    for (const char* key : {"k1", "k2"}) {
      const Json* curve = c.Array(*lens, lp, key, false, 1);
      if (curve == nullptr) continue;
      auto& out = std::string(key) == "k1" ? cam->lens.k1 : cam->lens.k2;
      out.clear();
      for (size_t i = 0; i < curve->size(); ++i) {
        auto v = c.NumberArray((*curve)[i], Join(Join(lp, key), i), 2);
        if (!v) continue;
        if ((*v)[0] < 0 || (*v)[0] > 1 || (!out.empty() && (*v)[0] <= out.back().first)) {
          c.Add(Join(Join(lp, key), i), (*curve)[i], "[zoom in 0..1 increasing, coefficient]");
          continue;
        }
        out.emplace_back((*v)[0], (*v)[1]);
      }
    }
    cam->lens.width_px = static_cast<int>(c.Integer(*lens, lp, "width_px", true, 16, 20000).value_or(0));
    cam->lens.height_px = static_cast<int>(c.Integer(*lens, lp, "height_px", true, 16, 20000).value_or(0));
    cam->lens.pixel_um = c.Number(*lens, lp, "pixel_um", true, 0.1, 50).value_or(0);
    if (const Json* curve = c.Array(*lens, lp, "zoom_curve_mm", true, 2)) {
      const std::string cp = Join(lp, "zoom_curve_mm");
      for (size_t i = 0; i < curve->size(); ++i) {
        auto v = c.NumberArray((*curve)[i], Join(cp, i), 2);
        if (!v) continue;
        if ((*v)[0] < 0 || (*v)[0] > 1 || (*v)[1] <= 0 ||
            (!cam->lens.zoom_curve_mm.empty() && ((*v)[0] <= cam->lens.zoom_curve_mm.back().first ||
                                                  (*v)[1] <= cam->lens.zoom_curve_mm.back().second))) {
          c.Add(Join(cp, i), (*curve)[i],
                "[zoom in 0..1, focal mm > 0], both strictly increasing along the curve");
          continue;
        }
        cam->lens.zoom_curve_mm.emplace_back((*v)[0], (*v)[1]);
      }
    }
  }
  if (const Json* m = c.Object(j, p, "mapping", false)) {
    const std::string mp = Join(p, "mapping");
    c.RejectUnknown(*m, mp, {"pan_zero_azimuth_deg", "tilt_offset_deg"});
    cam->mapping.pan_zero_azimuth_deg = c.Number(*m, mp, "pan_zero_azimuth_deg", false, -360, 360).value_or(0);
    cam->mapping.tilt_offset_deg = c.Number(*m, mp, "tilt_offset_deg", false, -45, 45).value_or(0);
  }
  if (const Json* t = c.Object(j, p, "timeouts", false)) {
    const std::string tp = Join(p, "timeouts");
    c.RejectUnknown(*t, tp, {"connect_s", "request_s", "move_s", "frame_s", "steady_s", "backoff_max_s",
                                "frozen_s"});
    TimeoutsConfig& to = cam->timeouts;
    to.connect_s = c.Number(*t, tp, "connect_s", false, 0.1, 120).value_or(to.connect_s);
    to.request_s = c.Number(*t, tp, "request_s", false, 0.1, 120).value_or(to.request_s);
    to.move_s = c.Number(*t, tp, "move_s", false, 0.1, 600).value_or(to.move_s);
    to.frame_s = c.Number(*t, tp, "frame_s", false, 0.1, 120).value_or(to.frame_s);
    to.steady_s = c.Number(*t, tp, "steady_s", false, 0, 30).value_or(to.steady_s);
    to.frozen_s = c.Number(*t, tp, "frozen_s", false, 0, 3600).value_or(to.frozen_s);
    to.backoff_max_s = c.Number(*t, tp, "backoff_max_s", false, 1, 3600).value_or(to.backoff_max_s);
  }
}

void ParseStation(JsonChecker& c, const Json& j, const std::string& p,
                  const std::vector<CameraConfig>& cameras, StationConfig* st) {
  c.RejectUnknown(j, p, {"name", "cameras"});
  st->name = c.String(j, p, "name", true).value_or("");
  const Json* cams = c.Object(j, p, "cameras", true);
  if (cams == nullptr) return;
  const std::string cp = Join(p, "cameras");
  for (auto it = cams->begin(); it != cams->end(); ++it) {
    const std::string tp = Join(cp, it.key());
    bool known = false;
    for (const auto& cam : cameras) known = known || cam.id == it.key();
    if (!known) {
      c.Add(tp, Json(it.key()), "the id of a camera in $.cameras");
      continue;
    }
    const Json& t = it.value();
    StationTarget target;
    if (t.is_object() && t.contains("preset")) {
      c.RejectUnknown(t, tp, {"preset"});
      target.preset = c.String(t, tp, "preset", true).value_or("");
    } else if (t.is_object()) {
      c.RejectUnknown(t, tp, {"pan_deg", "tilt_deg", "zoom"});
      auto pan = c.Number(t, tp, "pan_deg", true, -360, 360);
      auto tilt = c.Number(t, tp, "tilt_deg", true, -90, 90);
      auto zoom = c.Number(t, tp, "zoom", true, 0, 1);
      if (pan && tilt && zoom) target.position = drivers::PtzPosition{*pan, *tilt, *zoom};
    } else {
      c.Add(tp, t, "{pan_deg, tilt_deg, zoom} or {preset}");
    }
    st->targets[it.key()] = target;
  }
  if (st->targets.empty()) c.Add(cp, *cams, "at least one camera target");
}

void ParsePatrol(JsonChecker& c, const Json& j, const std::string& p,
                 const std::vector<CameraConfig>& cameras, PatrolConfig* patrol) {
  c.RejectUnknown(j, p, {"name", "schedule", "stations", "generate", "dwell_s", "speed"});
  patrol->name = c.String(j, p, "name", true).value_or("");
  for (char ch : patrol->name) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_') {
      c.Add(Join(p, "name"), Json(patrol->name), "letters, digits, '-' and '_' only (used in URLs)");
      break;
    }
  }
  if (const Json* s = c.Object(j, p, "schedule", true)) {
    const std::string sp = Join(p, "schedule");
    c.RejectUnknown(*s, sp, {"interval_s", "times_of_day", "daylight_only", "min_sun_elevation_deg"});
    ScheduleConfig& sc = patrol->schedule;
    sc.interval_s = c.Number(*s, sp, "interval_s", false, 1, 86400 * 30);
    if (const Json* tod = c.Array(*s, sp, "times_of_day", false)) {
      for (size_t i = 0; i < tod->size(); ++i) {
        const Json& t = (*tod)[i];
        std::optional<int> minutes = t.is_string() ? ParseTimeOfDay(t.get<std::string>()) : std::nullopt;
        if (!minutes) {
          c.Add(Join(Join(sp, "times_of_day"), i), t, "\"HH:MM\" (UTC, 00:00..23:59)");
          continue;
        }
        sc.times_of_day_min.push_back(*minutes);
      }
    }
    if (!s->contains("interval_s") && !s->contains("times_of_day")) {
      c.Add(sp, *s, "interval_s and/or times_of_day");
    }
    sc.daylight_only = c.Bool(*s, sp, "daylight_only", false).value_or(false);
    sc.min_sun_elevation_deg = c.Number(*s, sp, "min_sun_elevation_deg", false, -18, 60).value_or(0);
  }
  const bool has_stations = j.contains("stations"), has_generate = j.contains("generate");
  if (has_stations == has_generate) {
    c.Add(p, std::string("{...}"), "exactly one of \"stations\" or \"generate\"");
  }
  if (const Json* sts = c.Array(j, p, "stations", false, 1)) {
    std::set<std::string> names;
    for (size_t i = 0; i < sts->size(); ++i) {
      const std::string stp = Join(Join(p, "stations"), i);
      if (!(*sts)[i].is_object()) {
        c.Add(stp, (*sts)[i], "an object {name, cameras}");
        continue;
      }
      StationConfig st;
      ParseStation(c, (*sts)[i], stp, cameras, &st);
      if (!names.insert(st.name).second) c.Add(Join(stp, "name"), Json(st.name), "a unique station name");
      patrol->stations.push_back(st);
    }
  }
  if (const Json* g = c.Object(j, p, "generate", false)) {
    const std::string gp = Join(p, "generate");
    c.RejectUnknown(*g, gp, {"gsd_m", "max_stations", "shore_gsd_m", "max_shore_stations"});
    patrol->generate_gsd_m = c.Number(*g, gp, "gsd_m", true, 0.005, 10);
    patrol->generate_max_stations =
        static_cast<int>(c.Integer(*g, gp, "max_stations", false, 1, 500).value_or(24));
    patrol->generate_shore_gsd_m = c.Number(*g, gp, "shore_gsd_m", false, 0.02, 10);
    patrol->generate_max_shore_stations =
        static_cast<int>(c.Integer(*g, gp, "max_shore_stations", false, 0, 500).value_or(40));
  }
  patrol->dwell_s = c.Number(j, p, "dwell_s", false, 0, 600).value_or(0);
  patrol->speed = c.Number(j, p, "speed", false, 0.01, 1).value_or(1);
}

}  // namespace

const CameraConfig* Config::FindCamera(const std::string& id) const {
  for (const auto& c : cameras) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

const PatrolConfig* Config::FindPatrol(const std::string& name) const {
  for (const auto& p : patrols) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

ConfigError::ConfigError(const std::string& source, std::vector<ConfigIssue> issues)
    : std::runtime_error([&] {
        std::string m = source + ": " + std::to_string(issues.size()) + " error(s)";
        for (const auto& i : issues) m += "\n  " + source + ": " + i.ToString();
        return m;
      }()),
      issues_(std::move(issues)) {}

Config ParseConfig(const std::string& json_text, const std::string& source,
                   const std::string& base_dir, std::vector<ConfigIssue>* issues,
                   std::set<std::string>* known_keys) {
  Config cfg;
  cfg.source = source;
  Json root;
  try {
    root = Json::parse(json_text);
  } catch (const Json::parse_error& e) {
    issues->push_back({"$", "unparseable text", std::string("valid JSON (") + e.what() + ")"});
    return cfg;
  }
  JsonChecker c(issues);
  c.RecordKnownKeys(known_keys);
  if (!root.is_object()) {
    c.Add("$", root, "a JSON object");
    return cfg;
  }
  c.RejectUnknown(root, "$", {"format", "site", "cameras", "patrols", "storage", "api",
                              "measurement", "logging"});
  if (auto f = c.String(root, "$", "format", false); f && *f != "icewatchd-config/1") {
    c.Add("$.format", Json(*f), "\"icewatchd-config/1\"");
  }
  if (const Json* s = c.Object(root, "$", "site", true)) ParseSite(c, *s, "$.site", base_dir, &cfg.site);
  if (const Json* cams = c.Array(root, "$", "cameras", true, 1)) {
    std::set<std::string> ids;
    for (size_t i = 0; i < cams->size(); ++i) {
      const std::string cp = Join("$.cameras", i);
      if (!(*cams)[i].is_object()) {
        c.Add(cp, (*cams)[i], "a camera object");
        continue;
      }
      CameraConfig cam;
      ParseCamera(c, (*cams)[i], cp, base_dir, cfg.site, &cam);
      if (!cam.id.empty() && !ids.insert(cam.id).second) {
        c.Add(Join(cp, "id"), Json(cam.id), "a unique camera id");
      }
      cfg.cameras.push_back(cam);
    }
  }
  if (const Json* pats = c.Array(root, "$", "patrols", true, 1)) {
    std::set<std::string> names;
    for (size_t i = 0; i < pats->size(); ++i) {
      const std::string pp = Join("$.patrols", i);
      if (!(*pats)[i].is_object()) {
        c.Add(pp, (*pats)[i], "a patrol object");
        continue;
      }
      PatrolConfig patrol;
      ParsePatrol(c, (*pats)[i], pp, cfg.cameras, &patrol);
      if (!patrol.name.empty() && !names.insert(patrol.name).second) {
        c.Add(Join(pp, "name"), Json(patrol.name), "a unique patrol name");
      }
      cfg.patrols.push_back(patrol);
    }
  }
  if (const Json* s = c.Object(root, "$", "storage", true)) {
    c.RejectUnknown(*s, "$.storage", {"database", "image_dir", "retention"});
    cfg.storage.database = PathValue(c, *s, "$.storage", "database", true, base_dir);
    cfg.storage.image_dir = PathValue(c, *s, "$.storage", "image_dir", true, base_dir);
    if (const Json* r = c.Object(*s, "$.storage", "retention", false)) {
      const std::string rp = "$.storage.retention";
      c.RejectUnknown(*r, rp, {"max_age_days", "max_total_mb"});
      cfg.storage.retention.max_age_days = c.Number(*r, rp, "max_age_days", false, 0.001, 36500).value_or(180);
      cfg.storage.retention.max_total_mb = c.Number(*r, rp, "max_total_mb", false, 1, 1e7).value_or(2048);
    }
  }
  if (const Json* a = c.Object(root, "$", "api", false)) {
    c.RejectUnknown(*a, "$.api", {"bind", "port", "token_file", "web_dir"});
    cfg.api.bind = c.String(*a, "$.api", "bind", false).value_or("127.0.0.1");
    cfg.api.port = static_cast<int>(c.Integer(*a, "$.api", "port", false, 0, 65535).value_or(8080));
    cfg.api.token_file = PathValue(c, *a, "$.api", "token_file", false, base_dir);
    cfg.api.web_dir = PathValue(c, *a, "$.api", "web_dir", false, base_dir);
  }
  if (const Json* m = c.Object(root, "$", "measurement", false)) {
    c.RejectUnknown(*m, "$.measurement", {"method", "fixed_area_m2"});
    cfg.measurement.method = c.OneOf(*m, "$.measurement", "method", false, {"stereo", "fixed"}).value_or("stereo");
    cfg.measurement.fixed_area_m2 = c.Number(*m, "$.measurement", "fixed_area_m2", cfg.measurement.method == "fixed", 0, 1e9).value_or(0);
  }
  if (const Json* l = c.Object(root, "$", "logging", false)) {
    c.RejectUnknown(*l, "$.logging", {"level"});
    cfg.log_level = c.OneOf(*l, "$.logging", "level", false,
                            {"trace", "debug", "info", "warn", "error", "critical", "off"})
                        .value_or("info");
  }
  return cfg;
}

Config LoadConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, {{"$", "<unreadable file>", "a readable JSON file"}});
  std::stringstream text;
  text << in.rdbuf();
  std::vector<ConfigIssue> issues;
  Config cfg = ParseConfig(text.str(), path, fs::absolute(path).parent_path().string(), &issues);
  if (!issues.empty()) throw ConfigError(path, std::move(issues));
  return cfg;
}

std::string ReadCameraPassword(const CameraConfig& camera) {
  std::string file = camera.password_file;
  if (!camera.credential.empty()) {
    const char* dir = std::getenv("CREDENTIALS_DIRECTORY");
    if (dir == nullptr) {
      throw std::runtime_error(camera.id + ": credential \"" + camera.credential +
                               "\" configured but $CREDENTIALS_DIRECTORY is not set "
                               "(LoadCredential= in the unit)");
    }
    file = (fs::path(dir) / camera.credential).string();
  }
  if (file.empty()) return {};
  std::ifstream in(file);
  if (!in) throw std::runtime_error(camera.id + ": cannot read password file " + file);
  std::string password;
  std::getline(in, password);
  while (!password.empty() && (password.back() == '\r' || password.back() == ' ')) password.pop_back();
  return password;
}

}  // namespace icewatch::daemon
