#include "sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

namespace icewatch::sim {
namespace {

using nlohmann::json;

std::string Describe(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

// A JSON value with its path, for errors like "f.json: $.cameras[1].enu[2]: expected ...".
class Node {
 public:
  Node(const json& value, std::string path, const std::string& source)
      : v_(value), path_(std::move(path)), source_(source) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw ScenarioError(source_ + ": " + path_ + ": " + what);
  }
  const std::string& path() const { return path_; }
  const json& raw() const { return v_; }

  bool Has(const std::string& key) const { return v_.is_object() && v_.contains(key); }
  Node operator[](const std::string& key) const {
    if (!v_.is_object()) Fail("expected an object, got " + Describe(v_));
    auto it = v_.find(key);
    if (it == v_.end()) throw ScenarioError(source_ + ": " + path_ + "." + key + ": missing");
    return Node(*it, path_ + "." + key, source_);
  }
  Node At(std::size_t i) const { return Node(v_[i], path_ + "[" + std::to_string(i) + "]", source_); }
  std::size_t Size(std::size_t min_size = 0) const {
    if (!v_.is_array()) Fail("expected an array, got " + Describe(v_));
    if (v_.size() < min_size) {
      Fail("expected at least " + std::to_string(min_size) + " elements, got " +
           std::to_string(v_.size()));
    }
    return v_.size();
  }
  double Num() const {
    if (!v_.is_number()) Fail("expected a number, got " + Describe(v_));
    const double d = v_.get<double>();
    if (!std::isfinite(d)) Fail("expected a finite number");
    return d;
  }
  double Num(double lo, double hi) const {
    const double d = Num();
    if (d < lo || d > hi) {
      std::ostringstream os;
      os << "expected a number in [" << lo << ", " << hi << "], got " << d;
      Fail(os.str());
    }
    return d;
  }
  double Positive() const {
    const double d = Num();
    if (!(d > 0.0)) Fail("expected a positive number, got " + Describe(v_));
    return d;
  }
  long Int(long lo, long hi) const {
    const double d = Num();
    if (d != std::floor(d) || d < static_cast<double>(lo) || d > static_cast<double>(hi)) {
      Fail("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "], got " + Describe(v_));
    }
    return static_cast<long>(d);
  }
  bool Bool() const {
    if (!v_.is_boolean()) Fail("expected true or false, got " + Describe(v_));
    return v_.get<bool>();
  }
  std::string Str() const {
    if (!v_.is_string()) Fail("expected a string, got " + Describe(v_));
    return v_.get<std::string>();
  }
  Eigen::Vector3d Vec3() const {
    if (Size() != 3) Fail("expected [e, n, up], got " + Describe(v_));
    return {At(0).Num(), At(1).Num(), At(2).Num()};
  }
  Eigen::Vector2d Vec2() const {
    if (Size() != 2) Fail("expected 2 numbers, got " + Describe(v_));
    return {At(0).Num(), At(1).Num()};
  }

 private:
  const json& v_;
  std::string path_;
  const std::string& source_;
};

Curve ReadCurve(const Node& n) {
  Curve c;
  const std::size_t size = n.Size(1);
  for (std::size_t i = 0; i < size; ++i) {
    const Eigen::Vector2d p = n.At(i).Vec2();
    if (!c.empty() && !(p.x() > c.back().first)) {
      n.At(i).At(0).Fail("x must increase strictly along the curve");
    }
    c.emplace_back(p.x(), p.y());
  }
  return c;
}

Ring ReadRing(const Node& n) {
  Ring r;
  const std::size_t size = n.Size(3);
  for (std::size_t i = 0; i < size; ++i) r.push_back(n.At(i).Vec2());
  if (r.size() > 3 && r.front() == r.back()) r.pop_back();  // tolerate GeoJSON closing vertex
  if (r.size() < 3) n.Fail("a ring needs at least 3 distinct vertices");
  return r;
}

void ReadAppearanceFields(const Node& n, bool all_required, Appearance* a) {
  auto field = [&](const char* key, auto&& read) {
    if (all_required || n.Has(key)) read(n[key]);
  };
  field("sun_azimuth_deg", [&](const Node& v) { a->sun_azimuth_deg = v.Num(-360.0, 360.0); });
  field("sun_elevation_deg", [&](const Node& v) { a->sun_elevation_deg = v.Num(-90.0, 90.0); });
  field("fog_visibility_m", [&](const Node& v) { a->fog_visibility_m = v.Positive(); });
  field("noise_sigma", [&](const Node& v) { a->noise_sigma = v.Num(0.0, 100.0); });
  field("jpeg_quality", [&](const Node& v) { a->jpeg_quality = static_cast<int>(v.Int(1, 100)); });
  field("glare", [&](const Node& v) { a->glare = v.Bool(); });
  // The optional fields of issue 18 (absent: the first version's look).
  auto optional = [&](const char* key, auto&& read) {
    if (n.Has(key)) read(n[key]);
  };
  optional("sky", [&](const Node& v) {
    const std::string s = v.Str();
    if (s == "clear") {
      a->sky = SkyKind::kClear;
    } else if (s == "overcast") {
      a->sky = SkyKind::kOvercast;
    } else {
      v.Fail("expected \"clear\" or \"overcast\", got " + Describe(v.raw()));
    }
  });
  auto bgr = [](const Node& v) {
    if (v.Size() != 3) v.Fail("expected [b, g, r], got " + Describe(v.raw()));
    return Eigen::Vector3f(static_cast<float>(v.At(0).Num(0.0, 255.0)),
                           static_cast<float>(v.At(1).Num(0.0, 255.0)),
                           static_cast<float>(v.At(2).Num(0.0, 255.0)));
  };
  optional("light", [&](const Node& v) { a->light = v.Num(0.3, 1.5); });
  optional("water_bgr", [&](const Node& v) { a->water_bgr = bgr(v); });
  optional("reflection", [&](const Node& v) { a->reflection = v.Num(0.0, 1.0); });
  optional("ripple", [&](const Node& v) { a->ripple = v.Num(0.0, 2.0); });
  optional("snow_bgr", [&](const Node& v) { a->snow_bgr = bgr(v); });
  optional("grey_ice_bgr", [&](const Node& v) { a->grey_ice_bgr = bgr(v); });
  optional("clear_ice_bgr", [&](const Node& v) { a->clear_ice_bgr = bgr(v); });
  optional("wet", [&](const Node& v) { a->wet = v.Num(0.0, 1.0); });
  optional("treeline_m", [&](const Node& v) { a->treeline_m = v.Num(0.0, 40.0); });
  optional("land_snow", [&](const Node& v) { a->land_snow = v.Num(0.0, 1.0); });
}

ScenarioCamera ReadCamera(const Node& n) {
  ScenarioCamera c;
  c.id = n["id"].Str();
  if (c.id.empty()) n["id"].Fail("must not be empty");
  c.enu = n["enu"].Vec3();
  const Node t = n["truth"];
  c.truth.pan_zero_azimuth_deg = t["pan_zero_azimuth_deg"].Num(-360.0, 360.0);
  c.truth.tilt_offset_deg = t["tilt_offset_deg"].Num(-90.0, 90.0);
  c.truth.roll_deg = t["roll_deg"].Num(-180.0, 180.0);
  c.truth.focal_scale = t["focal_scale"].Positive();
  c.truth.principal_offset_px = t["principal_offset_px"].Vec2();
  if (t.Has("k1_offset")) c.truth.k1_offset = t["k1_offset"].Num(-1.0, 1.0);
  const Node s = n["sensor"];
  c.sensor.width = static_cast<int>(s["width"].Int(16, 16384));
  c.sensor.height = static_cast<int>(s["height"].Int(16, 16384));
  c.sensor.pixel_um = s["pixel_um"].Positive();
  const Node l = n["lens"];
  c.lens.zoom_curve_mm = ReadCurve(l["zoom_curve_mm"]);
  for (std::size_t i = 0; i < c.lens.zoom_curve_mm.size(); ++i) {
    if (!(c.lens.zoom_curve_mm[i].second > 0.0)) {
      l["zoom_curve_mm"].At(i).At(1).Fail("focal length must be positive");
    }
    if (i > 0 && c.lens.zoom_curve_mm[i].second < c.lens.zoom_curve_mm[i - 1].second) {
      l["zoom_curve_mm"].At(i).At(1).Fail("focal length must not decrease with zoom");
    }
  }
  c.lens.k1 = ReadCurve(l["k1"]);
  c.lens.k2 = ReadCurve(l["k2"]);
  const Node p = n["ptz"];
  c.ptz.pan_speed_dps = p["pan_speed_dps"].Positive();
  c.ptz.tilt_speed_dps = p["tilt_speed_dps"].Positive();
  c.ptz.zoom_full_range_s = p["zoom_full_range_s"].Num(0.0, 1e6);
  c.ptz.settle_s = p["settle_s"].Num(0.0, 1e6);
  c.ptz.repeatability_deg = p["repeatability_deg"].Num(0.0, 90.0);
  c.ptz.backlash_deg = p["backlash_deg"].Num(0.0, 90.0);
  c.ptz.report_resolution_deg = p["report_resolution_deg"].Num(0.0, 90.0);
  const Node tr = p["tilt_range_deg"];
  const Eigen::Vector2d range = tr.Vec2();
  if (!(range.x() < range.y()) || range.x() < -90.0 || range.y() > 180.0) {
    tr.Fail("expected [min, max] with min < max within [-90, 180], got " + Describe(tr.raw()));
  }
  c.ptz.tilt_min_deg = range.x();
  c.ptz.tilt_max_deg = range.y();
  const Node w = n["wind"];
  c.wind.jitter_deg = w["jitter_deg"].Num(0.0, 90.0);
  c.wind.period_s = w["period_s"].Positive();
  c.seed = static_cast<unsigned>(n["seed"].Int(0, 4294967295L));
  return c;
}

IceSurface ReadSurface(const Node& n) {
  const std::string s = n.Str();
  if (s == "clear") return IceSurface::kClear;
  if (s == "grey" || s == "gray") return IceSurface::kGrey;
  if (s == "snow") return IceSurface::kSnow;
  n.Fail("expected \"clear\", \"grey\" or \"snow\", got " + Describe(n.raw()));
}

Scenario Read(const Node& root) {
  Scenario sc;
  const std::string format = root["format"].Str();
  if (format != "icewatch-scenario/1") {
    root["format"].Fail("expected \"icewatch-scenario/1\", got " + Describe(root["format"].raw()));
  }
  sc.name = root["name"].Str();
  const Node o = root["origin"];
  sc.origin.lat_deg = o["lat"].Num(-90.0, 90.0);
  sc.origin.lon_deg = o["lon"].Num(-180.0, 360.0);
  sc.origin.h_m = o["h"].Num();
  sc.surface_up_m = root["surface_up_m"].Num();
  sc.reservoir = ReadRing(root["reservoir"]);
  if (root.Has("reservoir_area_m2")) sc.reservoir_area_m2 = root["reservoir_area_m2"].Positive();
  if (root.Has("truth")) {
    const Node truth = root["truth"];
    if (truth.Has("waterline")) sc.waterline = ReadRing(truth["waterline"]);
  }

  const Node cams = root["cameras"];
  std::set<std::string> ids;
  for (std::size_t i = 0, n = cams.Size(1); i < n; ++i) {
    sc.cameras.push_back(ReadCamera(cams.At(i)));
    if (!ids.insert(sc.cameras.back().id).second) cams.At(i)["id"].Fail("duplicate camera id");
  }
  const Node gcps = root["gcps"];
  for (std::size_t i = 0, n = gcps.Size(); i < n; ++i) {
    const Node g = gcps.At(i);
    Gcp gcp;
    gcp.id = g["id"].Str();
    gcp.enu = g["enu"].Vec3();
    gcp.truth_enu = g.Has("truth_enu") ? g["truth_enu"].Vec3() : gcp.enu;
    sc.gcps.push_back(gcp);
  }
  const Node lms = root["landmarks"];
  for (std::size_t i = 0, n = lms.Size(); i < n; ++i) {
    const Node l = lms.At(i);
    Landmark lm;
    lm.kind = l["kind"].Str();
    lm.enu = l["enu"].Vec3();
    lm.height_m = l["height_m"].Positive();
    lm.width_m = l["width_m"].Positive();
    sc.landmarks.push_back(lm);
  }
  ReadAppearanceFields(root["appearance"], true, &sc.appearance);

  const Node ice = root["ice"];
  for (std::size_t i = 0, n = ice.Size(); i < n; ++i) {
    const Node e = ice.At(i);
    IceEpoch ep;
    ep.from_iso = e["from"].Str();
    try {
      ep.from = ParseIsoTime(ep.from_iso);
    } catch (const std::invalid_argument& err) {
      e["from"].Fail(err.what());
    }
    ep.surface = ReadSurface(e["surface"]);
    const Node polys = e["polygons"];
    for (std::size_t j = 0, np = polys.Size(); j < np; ++j) {
      const Node poly = polys.At(j);
      Polygon pg;
      for (std::size_t k = 0, nr = poly.Size(1); k < nr; ++k) pg.push_back(ReadRing(poly.At(k)));
      ep.polygons.push_back(std::move(pg));
    }
    ep.truth_area_m2 = e["truth_area_m2"].Num(0.0, 1e12);
    if (e.Has("truth")) {
      const Node t = e["truth"];
      if (t.Has("water_level_offset_m")) {
        ep.water_level_offset_m = t["water_level_offset_m"].Num(-100.0, 100.0);
      }
    }
    if (e.Has("gauge_up_m")) ep.gauge_up_m = e["gauge_up_m"].Num();
    ep.appearance = sc.appearance;
    if (e.Has("appearance")) ReadAppearanceFields(e["appearance"], false, &ep.appearance);
    sc.ice.push_back(std::move(ep));
  }
  std::stable_sort(sc.ice.begin(), sc.ice.end(),
                   [](const IceEpoch& a, const IceEpoch& b) { return a.from < b.from; });
  return sc;
}

}  // namespace

double Interpolate(const Curve& curve, double x) {
  if (curve.empty()) return 0.0;
  if (x <= curve.front().first) return curve.front().second;
  if (x >= curve.back().first) return curve.back().second;
  for (std::size_t i = 1; i < curve.size(); ++i) {
    if (x <= curve[i].first) {
      const auto& [x0, y0] = curve[i - 1];
      const auto& [x1, y1] = curve[i];
      return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
    }
  }
  return curve.back().second;
}

const ScenarioCamera* Scenario::FindCamera(const std::string& id) const {
  for (const auto& c : cameras) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

const IceEpoch* Scenario::IceAt(Clock::time_point t) const {
  const IceEpoch* found = nullptr;
  for (const auto& e : ice) {
    if (e.from <= t) found = &e;
  }
  return found;
}

Scenario ParseScenario(const std::string& json_text, const std::string& source_name) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    throw ScenarioError(source_name + ": not valid JSON: " + e.what());
  }
  return Read(Node(doc, "$", source_name));
}

Scenario LoadScenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open the scenario file");
  std::ostringstream buf;
  buf << in.rdbuf();
  return ParseScenario(buf.str(), path);
}

Clock::time_point ParseIsoTime(const std::string& iso) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, consumed = 0;
  double s = 0.0;
  if (std::sscanf(iso.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%n", &y, &mo, &d, &h, &mi, &s, &consumed) !=
          6 ||
      consumed <= 0) {
    throw std::invalid_argument("expected an ISO 8601 UTC time like 2026-12-05T00:00:00Z, got \"" +
                                iso + "\"");
  }
  const std::string rest = iso.substr(static_cast<std::size_t>(consumed));
  int offset_min = 0;
  if (rest == "Z" || rest == "z") {
    offset_min = 0;
  } else if (rest.size() == 6 && (rest[0] == '+' || rest[0] == '-') && rest[3] == ':') {
    int oh = 0, om = 0;
    if (std::sscanf(rest.c_str() + 1, "%2d:%2d", &oh, &om) != 2) {
      throw std::invalid_argument("bad UTC offset in \"" + iso + "\"");
    }
    offset_min = (rest[0] == '+' ? 1 : -1) * (oh * 60 + om);
  } else {
    throw std::invalid_argument("expected a time ending in Z or +HH:MM, got \"" + iso + "\"");
  }
  using namespace std::chrono;
  const year_month_day ymd{year{y}, month{static_cast<unsigned>(mo)}, day{static_cast<unsigned>(d)}};
  if (!ymd.ok() || h > 23 || mi > 59 || s < 0.0 || s >= 61.0) {
    throw std::invalid_argument("not a valid date/time: \"" + iso + "\"");
  }
  const auto day_start = sys_days(ymd);
  const auto since = hours(h) + minutes(mi) - minutes(offset_min);
  return time_point_cast<Clock::duration>(day_start) + duration_cast<Clock::duration>(since) +
         duration_cast<Clock::duration>(duration<double>(s));
}

std::string FormatIsoTime(Clock::time_point t) {
  using namespace std::chrono;
  const auto ms_total = floor<milliseconds>(t);
  const auto day = floor<days>(ms_total);
  const year_month_day ymd{day};
  const auto in_day = ms_total - day;
  const auto h = duration_cast<hours>(in_day);
  const auto mi = duration_cast<minutes>(in_day - h);
  const auto s = duration_cast<seconds>(in_day - h - mi);
  const auto ms = (in_day - h - mi - s).count();
  char buf[40];
  if (ms != 0) {
    std::snprintf(buf, sizeof buf, "%04d-%02u-%02uT%02d:%02d:%02dZ", static_cast<int>(ymd.year()),
                  static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()),
                  static_cast<int>(h.count()), static_cast<int>(mi.count()),
                  static_cast<int>(s.count()));
    std::string out(buf);
    char frac[8];
    std::snprintf(frac, sizeof frac, ".%03d", static_cast<int>(ms));
    out.insert(out.size() - 1, frac);
    return out;
  }
  std::snprintf(buf, sizeof buf, "%04d-%02u-%02uT%02d:%02d:%02dZ", static_cast<int>(ymd.year()),
                static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()),
                static_cast<int>(h.count()), static_cast<int>(mi.count()),
                static_cast<int>(s.count()));
  return buf;
}

}  // namespace icewatch::sim
