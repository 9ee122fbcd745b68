#include "bench/daemon_season.h"

#include <signal.h>
#include <unistd.h>

#include <GeographicLib/LocalCartesian.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

// Eigen before httplib: <resolv.h> (via httplib) defines _res, an Eigen parameter name.
// clang-format off
#include <Eigen/Core>
#include <httplib.h>
// clang-format on

#include "daemon/store.h"
#include "daemon/time_util.h"
#include "sim/ptz_mechanics.h"
#include "sim/scenario.h"
#include "tests/camsim_process.h"
#include "tests/e2e/daemon_process.h"

namespace icewatch::bench {

namespace {

using namespace std::chrono_literals;
using Json = nlohmann::json;

[[noreturn]] void Bad(const std::string& option, const std::string& why) {
  throw std::invalid_argument(option + ": " + why);
}

int ParseInt(const std::string& option, const std::string& text, long lo, long hi) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) Bad(option, "expected an integer, got '" + text + "'");
  if (v < lo || v > hi) {
    Bad(option, text + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
  }
  return static_cast<int>(v);
}

Json Get(int port, const std::string& path) {
  httplib::Client c("127.0.0.1", port);
  auto r = c.Get(path.c_str());
  if (!r || r->status != 200) return Json();
  try {
    return Json::parse(r->body);
  } catch (const std::exception&) {
    return Json();
  }
}

double Num(const Json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
}

// The site as a user knows it from the scenario (origin, surface, shoreline, GCPs, camera
// positions and datasheets) in config/demo.json's template.
void ApplyScenarioSite(const sim::Scenario& sc, Json* cfg) {
  Json& site = (*cfg)["site"];
  site["origin"] = {{"lat_deg", sc.origin.lat_deg}, {"lon_deg", sc.origin.lon_deg},
                    {"h_m", sc.origin.h_m}};
  site["surface"]["up_m"] = sc.surface_up_m;
  site["shoreline_enu"] = Json::array();
  for (const auto& p : sc.reservoir) site["shoreline_enu"].push_back({p.x(), p.y()});
  site["gcps"] = Json::array();
  for (const auto& g : sc.gcps) {
    site["gcps"].push_back({{"id", g.id}, {"enu", {g.enu.x(), g.enu.y(), g.enu.z()}}});
  }
  const Json templ = (*cfg)["cameras"][0];
  Json cams = Json::array();
  for (const auto& c : sc.cameras) {
    Json cam = templ;
    for (const auto& existing : (*cfg)["cameras"]) {
      if (existing["id"] == c.id) cam = existing;
    }
    cam["id"] = c.id;
    cam["position"] = {{"enu", {c.enu.x(), c.enu.y(), c.enu.z()}}};
    auto curve = [](const auto& v) {
      Json a = Json::array();
      for (const auto& [x, y] : v) a.push_back({x, y});
      return a;
    };
    cam["lens"] = {{"width_px", c.sensor.width},
                   {"height_px", c.sensor.height},
                   {"pixel_um", c.sensor.pixel_um},
                   {"zoom_curve_mm", curve(c.lens.zoom_curve_mm)},
                   {"k1", curve(c.lens.k1)},
                   {"k2", curve(c.lens.k2)}};
    cams.push_back(cam);
  }
  (*cfg)["cameras"] = cams;
}

// The served boundary (WGS84 GeoJSON) back in the site's ENU frame.
std::vector<EnuPolygon2> ServedPolygons(const Json& fc, const sim::Scenario& sc) {
  GeographicLib::LocalCartesian enu(sc.origin.lat_deg, sc.origin.lon_deg, sc.origin.h_m);
  std::vector<EnuPolygon2> out;
  if (!fc.contains("features")) return out;
  for (const auto& f : fc["features"]) {
    const Json& g = f["geometry"];
    if (g.value("type", "") != "Polygon") continue;
    EnuPolygon2 poly;
    for (const auto& ring : g["coordinates"]) {
      EnuRing2 r;
      for (const auto& p : ring) {
        double x = 0, y = 0, z = 0;
        enu.Forward(p[1].get<double>(), p[0].get<double>(), sc.surface_up_m, x, y, z);
        r.emplace_back(x, y);
      }
      if (r.size() > 1 && (r.front() - r.back()).norm() < 1e-9) r.pop_back();
      if (r.size() >= 3) poly.push_back(std::move(r));
    }
    if (!poly.empty()) out.push_back(std::move(poly));
  }
  return out;
}

// The served figures of stored measurement `id` for `epoch` (patrol time and RSS left as they are).
void FillFromStore(daemon::Store& store, std::int64_t id, const sim::Scenario& scenario,
                   const sim::IceEpoch& epoch, DaemonEpochRow* row, double* reservoir) {
  const auto m = store.Measurement(id);
  if (!m) throw std::runtime_error("measurement " + std::to_string(id) + " not stored");
  *reservoir = m->reservoir_area_m2;
  row->epoch = epoch.from_iso;
  row->served_m2 = m->area_m2.value_or(0.0);
  row->sigma_m2 = m->area_sigma_m2.value_or(0.0);
  row->truth_m2 = epoch.truth_area_m2;
  row->error_m2 = row->served_m2 - row->truth_m2;
  row->error_pct = *reservoir > 0 ? 100.0 * row->error_m2 / *reservoir : 0.0;
  row->coverage = m->coverage;
  row->observed_ice_m2 = m->observed_ice_m2.value_or(0.0);
  row->estimated_ice_m2 = m->estimated_ice_m2.value_or(0.0);
  row->unobserved_area_m2 = m->unobserved_area_m2.value_or(0.0);
  row->stations = m->stations_total;
  row->declared = m->open_water_declaration_id.has_value();
  if (auto b = store.Boundary(id)) {
    const Json fc = Json::parse(*b);
    if (fc.contains("properties") && fc["properties"].contains("uncertainty")) {
      row->uncertainty = fc["properties"]["uncertainty"];
      const Json& u = row->uncertainty;
      if (row->declared && u.contains("measured_area_m2") && u["measured_area_m2"].is_number()) {
        row->measured_m2 = u["measured_area_m2"].get<double>();
      }
    }
    row->split = CompareWithTruth(ServedPolygons(fc, scenario), epoch.polygons, scenario.reservoir);
  }
}

void PrintRow(const DaemonEpochRow& row, std::FILE* out) {
  if (out == nullptr) return;
  std::fprintf(out, "%s\n", RowLine(row).c_str());
  std::fprintf(out, "    where: %s\n", row.split.Line().c_str());
  if (row.declared) {
    std::fprintf(out,
                 "    declared open water: served 0 m2 on the operator's word; the pipeline "
                 "measured %.0f m2 (sigma %.0f) of that patrol\n",
                 row.measured_m2, Num(row.uncertainty, "measured_area_sigma_m2"));
  }
  if (!row.uncertainty.empty()) {
    const Json& u = row.uncertainty;
    const double listed2 = Num(u, "edge_sigma_m2") * Num(u, "edge_sigma_m2") +
                           Num(u, "random_sigma_m2") * Num(u, "random_sigma_m2") +
                           Num(u, "unobserved_sigma_m2") * Num(u, "unobserved_sigma_m2");
    // Parts the daemon serves in full (contested_sigma_m2) or not: what the total holds beyond
    // the three it lists.
    const double rest = u.contains("contested_sigma_m2")
                            ? Num(u, "contested_sigma_m2")
                            : std::sqrt(std::max(0.0, row.sigma_m2 * row.sigma_m2 - listed2));
    std::fprintf(out,
                 "    sigma parts m2: edge %.0f (median s_n %.3f m), points %.0f, unobserved %.0f, "
                 "weak evidence %.0f\n",
                 Num(u, "edge_sigma_m2"), Num(u, "median_edge_normal_sigma_m"),
                 Num(u, "random_sigma_m2"), Num(u, "unobserved_sigma_m2"), rest);
  }
  std::fflush(out);
}

// The scenario with camera seeds for `seed` (as bench accuracy seeds its SimCameras).
std::string SeededScenario(const std::string& path, unsigned seed, const std::string& dir) {
  std::ifstream in(path);
  Json j = Json::parse(in);
  for (std::size_t i = 0; i < j["cameras"].size(); ++i) {
    j["cameras"][i]["seed"] = seed * 7919u + static_cast<unsigned>(i) * 104729u + 1u;
  }
  const std::string out = dir + "/scenario-seed" + std::to_string(seed) + ".json";
  std::ofstream(out) << j.dump(2);
  return out;
}

double PeakRssMb(pid_t pid, double* peak) {
  const double mb = static_cast<double>(RssKb(pid)) / 1024.0;
  *peak = std::max(*peak, mb);
  return mb;
}

struct SeasonRun {
  std::string scenario_path;
  unsigned seed = 0;
  bool seeded = false;
};

void RunOneSeason(const DaemonSeasonOptions& options, const SeasonRun& run,
                  const std::string& dir, std::FILE* out, DaemonSeasonReport* report) {
  const sim::Scenario scenario = sim::LoadScenario(run.scenario_path);
  const std::vector<int> epochs =
      SelectEpochs(options.epochs, static_cast<int>(scenario.ice.size()));
  const std::string calibration = dir + "/calibration.json";
  const std::string cmd = std::string(ICEWATCH_BIN_DIR) + "/icewatch calibrate --scenario '" +
                          run.scenario_path + "' --out '" + calibration + "' >'" + dir +
                          "/calibrate.log' 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    throw std::runtime_error("calibration failed: " + cmd);
  }
  const std::string token = "bench-camsim-token-0123456789";
  Json demo;
  {
    std::ifstream in(std::string(ICEWATCH_SOURCE_DIR) + "/config/demo.json");
    demo = Json::parse(in);
  }
  for (int e : epochs) {
    const auto& epoch = scenario.ice[e];
    // Shortly after the epoch starts (and before the next one), as bench accuracy.
    auto t = epoch.from + std::chrono::minutes(30);
    if (e + 1 < static_cast<int>(scenario.ice.size())) {
      t = std::min(t, epoch.from + (scenario.ice[e + 1].from - epoch.from) / 4);
    }
    const std::string iso = daemon::FormatIso(t);
    testing::CamsimProcess camsim({"--scenario", run.scenario_path, "--time", iso, "--fps",
                                   std::to_string(options.fps)},
                                  60.0);
    std::map<std::string, std::string> urls;
    for (const auto& c : camsim.cameras()) urls[c.id] = c.onvif;
    Json cfg = e2e::DemoSiteConfig(dir, urls, calibration, 8, token, testing::kCamsimPassword);
    ApplyScenarioSite(scenario, &cfg);
    for (auto& cam : cfg["cameras"]) {
      cam["url"] = urls.at(cam["id"].get<std::string>());
      cam["password_file"] = dir + "/camera.pass";
    }
    // The demo's own plan (DemoSiteConfig sets the one given), with or without its shore pass.
    cfg["patrols"][0]["generate"] = demo["patrols"][0]["generate"];
    if (!options.shore_pass) {
      cfg["patrols"][0]["generate"].erase("shore_gsd_m");
      cfg["patrols"][0]["generate"].erase("max_shore_stations");
    }
    const double speed = cfg["patrols"][0].value("speed", 1.0);
    e2e::DaemonProcess d(dir);
    if (!d.Start(d.WriteConfig(cfg), {}, std::chrono::seconds(60))) {
      throw std::runtime_error("icewatchd did not start:\n" + d.Log());
    }
    std::int64_t before = 0;
    {
      daemon::Store store(dir + "/state/icewatch.db");
      if (auto m = store.Latest()) before = m->id;
    }
    if (options.declare_open_water && e == epochs.front() && epoch.polygons.empty()) {
      httplib::Client c("127.0.0.1", d.port());
      const auto r = c.Post("/api/v1/references/open-water",
                            {{"Authorization", "Bearer " + token}},
                            R"({"patrols": 1, "note": "bench daemon: the season starts open"})",
                            "application/json");
      if (!r || r->status != 202) {
        throw std::runtime_error("epoch " + epoch.from_iso + ": the open-water declaration was " +
                                 (r ? "answered " + std::to_string(r->status) + ": " + r->body
                                    : std::string("not answered")));
      }
    }
    {
      httplib::Client c("127.0.0.1", d.port());
      c.Post("/api/v1/patrols/demo/run", {{"Authorization", "Bearer " + token}}, "",
             "application/json");  // 409 when the startup run already goes
    }
    double peak = 0.0;
    Json m;
    for (int i = 0; i < 24000; ++i) {  // 20 min
      PeakRssMb(d.pid(), &peak);
      Json p = Get(d.port(), "/api/v1/patrols");
      if (!p.is_null() && !p["patrols"][0]["running"].get<bool>()) {
        Json latest = Get(d.port(), "/api/v1/ice/latest");
        if (!latest.is_null() && latest["id"].get<std::int64_t>() > before) {
          m = latest;
          break;
        }
      }
      std::this_thread::sleep_for(50ms);
    }
    const std::string log_path = dir + "/icewatchd-" + (run.seeded ? std::to_string(run.seed) + "-" : "") +
                                 epoch.from_iso.substr(0, 10) + ".log";
    if (m.is_null()) {
      std::ofstream(log_path) << d.Log();
      throw std::runtime_error("epoch " + epoch.from_iso + ": no measurement (log " + log_path +
                               ")");
    }
    Json runs = Get(d.port(), "/api/v1/patrols");
    DaemonEpochRow row;
    row.seed = run.seed;
    row.seeded = run.seeded;
    row.epoch = epoch.from_iso;
    row.scene_time = iso;
    row.patrol_s = runs["patrols"][0]["last_run"]["duration_s"].get<double>();
    const std::int64_t id = m["id"].get<std::int64_t>();
    row.bound_s = CamsimBounds(run.scenario_path, dir + "/state/icewatch.db", {id}, speed).at(0);
    // 3 s after the patrol (streams open), then between patrols (the workers pause their
    // streams 10 s after the last station, at their next 5 s health poll).
    const auto t_done = std::chrono::steady_clock::now();
    std::this_thread::sleep_until(t_done + 3s);
    row.rss_after_mb = PeakRssMb(d.pid(), &peak);
    std::this_thread::sleep_until(
        t_done + std::chrono::milliseconds(static_cast<long>(options.between_patrols_s * 1000)));
    row.rss_between_mb = static_cast<double>(RssKb(d.pid())) / 1024.0;
    row.rss_peak_mb = peak;
    d.StopAndWait(SIGTERM, 20s);
    std::ofstream(log_path) << d.Log();
    {
      daemon::Store store(dir + "/state/icewatch.db");
      FillFromStore(store, id, scenario, epoch, &row, &report->reservoir_area_m2);
    }
    PrintRow(row, out);
    report->rows.push_back(std::move(row));
  }
}

}  // namespace

void DaemonSeasonOptions::Check() const {
  if (scenario.empty()) Bad("--scenario", "missing");
  if (!std::filesystem::is_regular_file(scenario)) Bad("--scenario", scenario + ": no such file");
  if (fps < 1 || fps > 30) Bad("--fps", "must be in 1..30, got " + std::to_string(fps));
  if (!(between_patrols_s >= 0.0) || !std::isfinite(between_patrols_s)) {
    Bad("--between-s", "must be >= 0");
  }
  SelectEpochs(epochs, 1 << 20);  // the spec's syntax (its range is checked on the scenario)
}

std::vector<int> SelectEpochs(const std::string& spec, int n) {
  std::vector<int> out;
  if (spec == "all") {
    for (int i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  if (spec.empty()) Bad("--epochs", "empty: expected all, N, I-J or I,J,...");
  if (spec.find_first_of("-,") == std::string::npos) {
    const int k = ParseInt("--epochs", spec, 1, 1 << 20);
    for (int i = 0; i < std::min(k, n); ++i) out.push_back(i);
    return out;
  }
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto dash = item.find('-');
    int a = 0, b = 0;
    if (dash == std::string::npos) {
      a = b = ParseInt("--epochs", item, 1, 1 << 20);
    } else {
      a = ParseInt("--epochs", item.substr(0, dash), 1, 1 << 20);
      b = ParseInt("--epochs", item.substr(dash + 1), 1, 1 << 20);
    }
    if (b < a) Bad("--epochs", "range " + item + " runs backwards");
    if (b > n) {
      Bad("--epochs", "epoch " + std::to_string(b) + " asked, the scenario has " +
                          std::to_string(n));
    }
    for (int i = a; i <= b; ++i) {
      if (std::find(out.begin(), out.end(), i - 1) != out.end()) {
        Bad("--epochs", "epoch " + std::to_string(i) + " given twice");
      }
      out.push_back(i - 1);
    }
  }
  std::sort(out.begin(), out.end());  // a season runs in time order
  return out;
}

DaemonSeasonOptions ParseDaemonSeasonArgs(const std::vector<std::string>& args,
                                          const std::string& default_scenario) {
  DaemonSeasonOptions o;
  o.scenario = default_scenario;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--no-shore-pass") {
      o.shore_pass = false;
      continue;
    }
    if (a == "--no-open-water-declaration") {
      o.declare_open_water = false;
      continue;
    }
    const bool takes_value = a == "--scenario" || a == "--epochs" || a == "--seeds" ||
                             a == "--fps" || a == "--json" || a == "--between-s" ||
                             a == "--score-db";
    if (!takes_value) Bad(a, "unknown option");
    if (i + 1 >= args.size()) Bad(a, "needs a value");
    const std::string& v = args[++i];
    if (a == "--scenario") {
      o.scenario = v;
    } else if (a == "--epochs") {
      o.epochs = v;
    } else if (a == "--fps") {
      o.fps = ParseInt("--fps", v, 1, 30);
    } else if (a == "--json") {
      o.json_out = v;
    } else if (a == "--score-db") {
      o.score_db = v;
    } else if (a == "--between-s") {
      try {
        std::size_t used = 0;
        o.between_patrols_s = std::stod(v, &used);
        if (used != v.size()) throw std::invalid_argument(v);
      } catch (const std::exception&) {
        Bad("--between-s", "expected seconds, got '" + v + "'");
      }
    } else {  // --seeds
      std::stringstream ss(v);
      std::string item;
      while (std::getline(ss, item, ',')) {
        const unsigned s = static_cast<unsigned>(ParseInt("--seeds", item, 0, 1 << 30));
        if (std::find(o.seeds.begin(), o.seeds.end(), s) != o.seeds.end()) {
          Bad("--seeds", "seed " + item + " given twice");
        }
        o.seeds.push_back(s);
      }
      if (o.seeds.empty()) Bad("--seeds", "no seed given");
    }
  }
  o.Check();
  return o;
}

nlohmann::json TruthSplit::Json() const {
  return {{"served_polygons_m2", served_polygons_m2},
          {"truth_m2", truth_m2},
          {"truth_edge_length_m", truth_edge_length_m},
          {"bands_m", {{"edge", edge_band_m}, {"near", near_band_m}, {"shore", shore_band_m}}},
          {"false_ice_m2",
           {{"edge", false_edge_m2}, {"near", false_near_m2}, {"far", false_far_m2},
            {"shore", false_shore_m2}}},
          {"missed_ice_m2",
           {{"edge", missed_edge_m2}, {"near", missed_near_m2}, {"far", missed_far_m2},
            {"shore", missed_shore_m2}}}};
}

std::string TruthSplit::Line() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "false/missed ice m2: at the edge (<= %.0f m) +%.0f/-%.0f, near (<= %.0f m) "
                "+%.0f/-%.0f, far +%.0f/-%.0f, shore strip (%.0f m) +%.0f/-%.0f; true edge %.0f m",
                edge_band_m, false_edge_m2, missed_edge_m2, near_band_m, false_near_m2,
                missed_near_m2, false_far_m2, missed_far_m2, shore_band_m, false_shore_m2,
                missed_shore_m2, truth_edge_length_m);
  return buf;
}

TruthSplit CompareWithTruth(const std::vector<EnuPolygon2>& served,
                            const std::vector<EnuPolygon2>& truth, const EnuRing2& reservoir,
                            double pixel_m) {
  if (!(pixel_m > 0.0)) throw std::invalid_argument("CompareWithTruth: pixel_m must be > 0");
  if (reservoir.size() < 3) throw std::invalid_argument("CompareWithTruth: no reservoir ring");
  TruthSplit s;
  Eigen::Vector2d lo = reservoir[0], hi = reservoir[0];
  for (const auto& p : reservoir) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const int pad = 4;
  const int cols = static_cast<int>(std::ceil((hi.x() - lo.x()) / pixel_m)) + 2 * pad;
  const int rows = static_cast<int>(std::ceil((hi.y() - lo.y()) / pixel_m)) + 2 * pad;
  auto to_px = [&](const EnuRing2& ring) {
    std::vector<cv::Point> pts;
    for (const auto& p : ring) {
      pts.emplace_back(static_cast<int>(std::lround((p.x() - lo.x()) / pixel_m)) + pad,
                       static_cast<int>(std::lround((hi.y() - p.y()) / pixel_m)) + pad);
    }
    return pts;
  };
  auto fill = [&](const std::vector<EnuPolygon2>& polys) {
    cv::Mat1b out(rows, cols, static_cast<unsigned char>(0));
    for (const auto& poly : polys) {
      if (poly.empty()) continue;
      std::vector<cv::Point> ext = to_px(poly[0]);
      const cv::Rect box = cv::boundingRect(ext) & cv::Rect(0, 0, cols, rows);
      if (box.area() == 0) continue;
      cv::Mat1b one(box.size(), static_cast<unsigned char>(0));
      const cv::Point off(-box.x, -box.y);
      cv::fillPoly(one, std::vector<std::vector<cv::Point>>{ext}, 255, cv::LINE_8, 0, off);
      for (std::size_t h = 1; h < poly.size(); ++h) {
        cv::fillPoly(one, std::vector<std::vector<cv::Point>>{to_px(poly[h])}, 0, cv::LINE_8, 0,
                     off);
      }
      cv::Mat1b dst = out(box);
      cv::bitwise_or(dst, one, dst);
    }
    return out;
  };
  const cv::Mat1b inside = fill({{reservoir}});
  cv::Mat1b ice_served = fill(served) & inside, ice_truth = fill(truth) & inside;
  const double px_area = pixel_m * pixel_m;
  s.served_polygons_m2 = cv::countNonZero(ice_served) * px_area;
  s.truth_m2 = cv::countNonZero(ice_truth) * px_area;
  // The true edge: truth ice pixels with a 4-neighbour of truth water inside the reservoir.
  cv::Mat1b water_truth = inside & ~ice_truth;
  cv::Mat1b grown;
  cv::dilate(water_truth, grown, cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3)));
  const cv::Mat1b edge = ice_truth & grown;
  s.truth_edge_length_m = cv::countNonZero(edge) * pixel_m * M_PI / 4.0;
  cv::Mat1f to_edge, to_shore;
  cv::distanceTransform(~edge, to_edge, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::distanceTransform(inside, to_shore, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (!inside(r, c)) continue;
      const bool a = ice_served(r, c) != 0, b = ice_truth(r, c) != 0;
      if (a == b) continue;
      const double de = to_edge(r, c) * pixel_m, ds = to_shore(r, c) * pixel_m;
      double* slot = nullptr;
      if (ds <= s.shore_band_m) {
        slot = a ? &s.false_shore_m2 : &s.missed_shore_m2;
      } else if (de <= s.edge_band_m) {
        slot = a ? &s.false_edge_m2 : &s.missed_edge_m2;
      } else if (de <= s.near_band_m) {
        slot = a ? &s.false_near_m2 : &s.missed_near_m2;
      } else {
        slot = a ? &s.false_far_m2 : &s.missed_far_m2;
      }
      *slot += px_area;
    }
  }
  return s;
}

std::vector<DaemonEpochRow> ScoreStoredSeason(const std::string& db_path,
                                              const std::string& scenario_path,
                                              const std::string& epochs) {
  if (!std::filesystem::exists(db_path)) Bad("--score-db", db_path + ": no such file");
  const sim::Scenario scenario = sim::LoadScenario(scenario_path);
  const std::vector<int> selected = SelectEpochs(epochs, static_cast<int>(scenario.ice.size()));
  daemon::Store store(db_path);
  std::vector<daemon::MeasurementRecord> stored = store.History(std::nullopt, std::nullopt, 10000);
  std::reverse(stored.begin(), stored.end());  // oldest first
  std::vector<DaemonEpochRow> rows;
  double reservoir = 0.0;
  for (std::size_t k = 0; k < stored.size() && k < selected.size(); ++k) {
    DaemonEpochRow row;
    FillFromStore(store, stored[k].id, scenario, scenario.ice[selected[k]], &row, &reservoir);
    rows.push_back(std::move(row));
  }
  return rows;
}

DaemonSeasonReport RunDaemonSeason(const DaemonSeasonOptions& options, std::FILE* out) {
  options.Check();
  DaemonSeasonReport report;
  report.scenario = options.scenario;
  if (!options.score_db.empty()) {
    report.rows = ScoreStoredSeason(options.score_db, options.scenario, options.epochs);
    if (out != nullptr) {
      std::fprintf(out, "%s: stored measurements scored again\n%s\n", options.score_db.c_str(),
                   RowHeader().c_str());
      for (const auto& r : report.rows) PrintRow(r, out);
      std::fprintf(out, "%s\n", SummaryText(Summarise(report.rows)).c_str());
    }
    if (!options.json_out.empty()) std::ofstream(options.json_out) << DaemonSeasonJson(report).dump(2) << "\n";
    return report;
  }
  const std::string root = e2e::MakeTempDir("bench_daemon");
  report.state_dir = root;
  if (out != nullptr) {
    std::fprintf(out, "icewatchd against icewatch-camsim (ONVIF + RTSP at %d fps), %s; state and "
                 "logs in %s\n%s\n",
                 options.fps, options.scenario.c_str(), root.c_str(), RowHeader().c_str());
    std::fflush(out);
  }
  std::vector<SeasonRun> runs;
  if (options.seeds.empty()) {
    runs.push_back({options.scenario, 0, false});
  } else {
    for (unsigned s : options.seeds) runs.push_back({"", s, true});
  }
  for (SeasonRun& run : runs) {
    const std::string dir = run.seeded ? root + "/seed" + std::to_string(run.seed) : root;
    std::filesystem::create_directories(dir);
    if (run.seeded) run.scenario_path = SeededScenario(options.scenario, run.seed, dir);
    RunOneSeason(options, run, dir, out, &report);
  }
  if (out != nullptr) {
    std::fprintf(out, "%s\n", SummaryText(Summarise(report.rows)).c_str());
  }
  if (!options.json_out.empty()) {
    std::ofstream f(options.json_out);
    if (!f) throw std::runtime_error("--json " + options.json_out + ": cannot write");
    f << DaemonSeasonJson(report).dump(2) << "\n";
  }
  return report;
}

DaemonSeasonSummary Summarise(const std::vector<DaemonEpochRow>& rows) {
  DaemonSeasonSummary s;
  s.cases = static_cast<int>(rows.size());
  if (rows.empty()) return s;
  double sq = 0.0, sig = 0.0;
  std::vector<double> abs_pct;
  for (const auto& r : rows) {
    abs_pct.push_back(std::abs(r.error_pct));
    if (!r.declared) {  // a declared patrol's sigma 0 is the operator's word, not an estimate
      ++s.sigma_cases;
      s.within_2_sigma += std::abs(r.error_m2) <= 2.0 * r.sigma_m2;
      sq += r.error_m2 * r.error_m2;
      sig += r.sigma_m2 * r.sigma_m2;
    }
    s.max_abs_error_pct = std::max(s.max_abs_error_pct, std::abs(r.error_pct));
    if (r.bound_s > 0) s.worst_patrol_ratio = std::max(s.worst_patrol_ratio, r.patrol_s / r.bound_s);
    s.peak_rss_mb = std::max(s.peak_rss_mb, r.rss_peak_mb);
    s.max_between_rss_mb = std::max(s.max_between_rss_mb, r.rss_between_mb);
  }
  std::sort(abs_pct.begin(), abs_pct.end());
  s.median_abs_error_pct = abs_pct[abs_pct.size() / 2];
  if (abs_pct.size() % 2 == 0) {
    s.median_abs_error_pct = 0.5 * (abs_pct[abs_pct.size() / 2 - 1] + abs_pct[abs_pct.size() / 2]);
  }
  const double n = static_cast<double>(s.sigma_cases);
  s.rms_error_m2 = n > 0 ? std::sqrt(sq / n) : 0.0;
  s.rms_sigma_m2 = n > 0 ? std::sqrt(sig / n) : 0.0;
  s.accuracy_ok = s.max_abs_error_pct <= 0.3 && s.median_abs_error_pct <= 0.1;
  s.sigma_ok = n > 0 && s.within_2_sigma >= 0.95 * n && s.rms_sigma_m2 <= 3.0 * s.rms_error_m2;
  s.patrol_ok = s.worst_patrol_ratio <= 1.3;
  s.rss_ok = s.peak_rss_mb <= 200.0 && s.max_between_rss_mb <= 200.0;
  s.runtime_measured = s.peak_rss_mb > 0.0 && s.worst_patrol_ratio > 0.0;
  if (!s.runtime_measured) s.patrol_ok = s.rss_ok = false;
  return s;
}

std::string SummaryText(const DaemonSeasonSummary& s) {
  auto ok = [](bool b) { return b ? "meets" : "MISSES"; };
  const char* runtime = s.runtime_measured ? "" : " (not measured)";
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "summary over %d patrols:\n"
      "  accuracy: max |error| %.3f %% of the reservoir (target 0.3 %%), median %.3f %% "
      "(target 0.1 %%): %s\n"
      "  sigma: |error| <= 2 sigma in %d of %d measured patrols (target 95 %%); RMS sigma %.0f "
      "m2 against an RMS error of %.0f m2 (%.2fx, target <= 3x): %s\n"
      "  patrol: worst %.2fx its mechanical bound (target 1.3x): %s%s\n"
      "  RSS: peak %.1f MB during a patrol, %.1f MB between patrols (target 200 MB): %s%s",
      s.cases, s.max_abs_error_pct, s.median_abs_error_pct, ok(s.accuracy_ok), s.within_2_sigma,
      s.sigma_cases, s.rms_sigma_m2, s.rms_error_m2,
      s.rms_error_m2 > 0 ? s.rms_sigma_m2 / s.rms_error_m2 : 0.0, ok(s.sigma_ok),
      s.worst_patrol_ratio, ok(s.patrol_ok), runtime, s.peak_rss_mb, s.max_between_rss_mb,
      ok(s.rss_ok), runtime);
  return buf;
}

std::string RowHeader() {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-5s %-11s %8s %8s %7s %7s %6s %6s %7s %7s %6s %6s %6s %6s",
                "seed", "epoch", "served", "truth", "error", "err %", "sigma", "|e|/s", "cover",
                "patrol", "ratio", "rssMB", "after", "idle");
  return buf;
}

std::string RowLine(const DaemonEpochRow& r) {
  char ratio[32];
  if (r.declared) {
    std::snprintf(ratio, sizeof ratio, "%6s", "decl");
  } else {
    std::snprintf(ratio, sizeof ratio, "%6.2f",
                  r.sigma_m2 > 0 ? std::abs(r.error_m2) / r.sigma_m2 : INFINITY);
  }
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%-5s %-11s %8.0f %8.0f %+7.0f %+7.3f %6.0f %s %7.4f %7.1f %6.2f %6.0f %6.0f "
                "%6.0f",
                r.seeded ? std::to_string(r.seed).c_str() : "-", r.epoch.substr(0, 10).c_str(),
                r.served_m2, r.truth_m2, r.error_m2, r.error_pct, r.sigma_m2, ratio, r.coverage,
                r.patrol_s, r.bound_s > 0 ? r.patrol_s / r.bound_s : 0.0, r.rss_peak_mb,
                r.rss_after_mb, r.rss_between_mb);
  return buf;
}

nlohmann::json DaemonSeasonJson(const DaemonSeasonReport& report) {
  Json rows = Json::array();
  for (const auto& r : report.rows) {
    Json j = {{"epoch", r.epoch},
              {"scene_time", r.scene_time},
              {"served_m2", r.served_m2},
              {"truth_m2", r.truth_m2},
              {"error_m2", r.error_m2},
              {"error_pct_of_reservoir", r.error_pct},
              {"sigma_m2", r.sigma_m2},
              {"coverage", r.coverage},
              {"observed_ice_m2", r.observed_ice_m2},
              {"estimated_ice_m2", r.estimated_ice_m2},
              {"unobserved_area_m2", r.unobserved_area_m2},
              {"stations", r.stations},
              {"patrol_s", r.patrol_s},
              {"mechanical_bound_s", r.bound_s},
              {"rss_peak_mb", r.rss_peak_mb},
              {"rss_after_mb", r.rss_after_mb},
              {"rss_between_mb", r.rss_between_mb},
              {"uncertainty", r.uncertainty},
              {"truth_split", r.split.Json()},
              {"declared_open_water", r.declared}};
    if (r.declared) j["measured_m2"] = r.measured_m2;
    if (r.seeded) j["seed"] = r.seed;
    rows.push_back(j);
  }
  const DaemonSeasonSummary s = Summarise(report.rows);
  return {{"scenario", report.scenario},
          {"state_dir", report.state_dir},
          {"reservoir_area_m2", report.reservoir_area_m2},
          {"epochs", rows},
          {"summary",
           {{"max_abs_error_pct", s.max_abs_error_pct},
            {"median_abs_error_pct", s.median_abs_error_pct},
            {"within_2_sigma", s.within_2_sigma},
            {"cases", s.cases},
            {"rms_error_m2", s.rms_error_m2},
            {"rms_sigma_m2", s.rms_sigma_m2},
            {"worst_patrol_ratio", s.worst_patrol_ratio},
            {"peak_rss_mb", s.peak_rss_mb},
            {"max_between_rss_mb", s.max_between_rss_mb},
            {"accuracy_ok", s.accuracy_ok},
            {"sigma_ok", s.sigma_ok},
            {"patrol_ok", s.patrol_ok},
            {"rss_ok", s.rss_ok}}}};
}

long RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

std::vector<double> CamsimBounds(const std::string& scenario_path, const std::string& db_path,
                                 const std::vector<std::int64_t>& ids, double speed) {
  const sim::Scenario scenario = sim::LoadScenario(scenario_path);
  std::map<std::string, std::unique_ptr<sim::PtzMechanics>> heads;
  std::map<std::string, sim::PtzPose> at;  // camsim heads start at home
  for (const auto& c : scenario.cameras) {
    heads[c.id] = std::make_unique<sim::PtzMechanics>(c, c.seed);
    at[c.id] = sim::PtzPose{};
  }
  daemon::Store store(db_path);
  std::vector<double> bounds;
  for (std::int64_t id : ids) {
    std::map<std::string, double> station_s;  // station -> slowest camera's move + settle
    std::vector<std::string> order;
    for (const auto& o : store.Observations(id)) {  // in capture order
      if (!o.reported || !heads.count(o.camera_id)) continue;
      const auto& head = *heads.at(o.camera_id);
      const sim::PtzPose to{o.reported->pan_deg, o.reported->tilt_deg, o.reported->zoom};
      const double s = head.MoveDurationS(at[o.camera_id], to, speed) + head.camera().ptz.settle_s;
      at[o.camera_id] = to;
      if (!station_s.count(o.station)) order.push_back(o.station);
      station_s[o.station] = std::max(station_s[o.station], s);
    }
    double total = 0;
    for (const auto& st : order) total += station_s[st];
    bounds.push_back(total);
  }
  return bounds;
}

}  // namespace icewatch::bench
