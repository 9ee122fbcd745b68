#include "bench/accuracy_sites.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "measure/gcp_survey.h"

namespace icewatch::bench {

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Per-axis 1-sigma pointing error of one frame from the scenario's error fields (the same
// combination the accuracy benchmark's PTZ-only limit uses).
double PointingNoiseDeg(const sim::ScenarioCamera& c) {
  return std::sqrt(c.ptz.repeatability_deg * c.ptz.repeatability_deg +
                   0.25 * c.ptz.backlash_deg * c.ptz.backlash_deg +
                   0.5 * c.wind.jitter_deg * c.wind.jitter_deg);
}

ParameterCheck Check(const std::string& name, double solved, double truth, double se, double max_z,
                     bool angle) {
  ParameterCheck p;
  p.name = name;
  p.solved = solved;
  p.truth = truth;
  p.std_error = se;
  const double d = angle ? std::remainder(solved - truth, 360.0) : solved - truth;
  p.z = se > 0.0 ? std::abs(d) / se : (d == 0.0 ? 0.0 : std::numeric_limits<double>::infinity());
  p.ok = std::isfinite(se) && p.z <= max_z;
  return p;
}

SiteGeometry GeometryOf(const sim::Scenario& s, const nlohmann::json& doc) {
  SiteGeometry g;
  g.reservoir_area_m2 = s.reservoir_area_m2.value_or(0.0);
  const nlohmann::json gen = doc.value("generator", nlohmann::json::object());
  g.across_m = gen.value("across_m", 0.0);
  g.convex = gen.value("convex", false);
  g.layout = gen.value("layout", std::string("?"));
  g.baseline_m = gen.value("baseline_m", 0.0);
  if (gen.contains("epochs")) {
    for (const auto& e : gen["epochs"]) g.epochs.push_back(e.get<std::string>());
  }
  for (const auto& c : s.cameras) {
    g.camera_ids.push_back(c.id);
    g.heights_m.push_back(c.enu.z() - s.surface_up_m);
    g.pan_zero_deg.push_back(c.truth.pan_zero_azimuth_deg);
  }
  if (g.baseline_m == 0.0 && s.cameras.size() >= 2) {
    g.baseline_m = (s.cameras[0].enu - s.cameras[1].enu).head<2>().norm();
  }
  g.gcps = static_cast<int>(s.gcps.size());
  return g;
}

nlohmann::json ParameterJson(const ParameterCheck& p) {
  return {{"name", p.name},
          {"solved", p.solved},
          {"truth", p.truth},
          {"std_error", p.std_error},
          {"z", std::isfinite(p.z) ? p.z : 1e9},
          {"ok", p.ok}};
}

nlohmann::json SiteJson(const SiteResult& s) {
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : s.cameras) {
    nlohmann::json params = nlohmann::json::array();
    for (const auto& p : c.parameters) params.push_back(ParameterJson(p));
    cams.push_back({{"id", c.id},
                    {"pointing_noise_deg", c.pointing_noise_deg},
                    {"residual_rms_deg", c.residual_rms_deg},
                    {"residual_rms_px", c.residual_rms_px},
                    {"observations", c.observations},
                    {"frames", c.frames},
                    {"residual_ok", c.residual_ok},
                    {"parameters", params},
                    {"offsets_ok", c.offsets_ok}});
  }
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : s.frames) {
    frames.push_back({{"from", f.from},
                      {"truth_area_m2", f.truth_area_m2},
                      {"area_m2", f.area_m2},
                      {"area_error_pct_of_reservoir",
                       100.0 * f.area_abs_error_m2 / std::max(s.reservoir_area_m2, 1e-9)},
                      {"edge_rmse_m", f.edge_rmse_m},
                      {"edge_p95_m", f.edge_p95_m},
                      {"edge_ptz_limit_m", f.edge_ptz_limit_m},
                      {"edge_samples", f.edge_samples},
                      {"coverage", f.coverage},
                      {"seconds", f.seconds}});
  }
  const SiteGeometry& g = s.geometry;
  return {{"seed", s.seed},
          {"status", SiteStatusName(s.status)},
          {"failure", s.failure},
          {"geometry",
           {{"across_m", g.across_m},
            {"reservoir_area_m2", g.reservoir_area_m2},
            {"convex", g.convex},
            {"layout", g.layout},
            {"baseline_m", g.baseline_m},
            {"camera_ids", g.camera_ids},
            {"heights_m", g.heights_m},
            {"pan_zero_deg", g.pan_zero_deg},
            {"gcps", g.gcps},
            {"epochs", g.epochs}}},
          {"commissioning", {{"ok", s.commissioning_ok}, {"cameras", cams}}},
          {"frames", frames},
          {"max_area_error_pct_of_reservoir", s.max_area_error_pct},
          {"edge_scored", s.edge_scored},
          {"median_edge_rmse_m", s.median_edge_rmse_m},
          {"median_edge_ptz_limit_m", s.median_edge_ptz_limit_m},
          {"edge_ok", s.edge_ok},
          {"stations", s.stations},
          {"seconds", s.seconds}};
}

}  // namespace

void SitesOptions::Check() const {
  if (sites < 1 || sites > 1000) {
    throw std::invalid_argument("SitesOptions.sites: must be in 1..1000, got " +
                                std::to_string(sites));
  }
  if (jobs < 1 || jobs > 64) {
    throw std::invalid_argument("SitesOptions.jobs: must be in 1..64, got " + std::to_string(jobs));
  }
  if (static_cast<unsigned long long>(first_seed) + static_cast<unsigned>(sites) - 1 >
      std::numeric_limits<unsigned>::max()) {
    throw std::invalid_argument("SitesOptions.first_seed: first_seed + sites - 1 overflows");
  }
  if (!(residual_factor > 0.0)) {
    throw std::invalid_argument("SitesOptions.residual_factor: must be > 0");
  }
  if (!(max_z > 0.0)) throw std::invalid_argument("SitesOptions.max_z: must be > 0");
  if (!(area_target_pct > 0.0)) {
    throw std::invalid_argument("SitesOptions.area_target_pct: must be > 0");
  }
  if (!(edge_share_target >= 0.0 && edge_share_target <= 1.0)) {
    throw std::invalid_argument("SitesOptions.edge_share_target: must be in 0..1");
  }
  if (accuracy.verbose || !accuracy.diagnostics_prefix.empty() || accuracy.dump_frames) {
    throw std::invalid_argument(
        "SitesOptions.accuracy: verbose and the diagnostics take one site (use --scenario)");
  }
  generator.Check();
  accuracy.Check();
}

const char* SiteStatusName(SiteStatus status) {
  switch (status) {
    case SiteStatus::kMeasured:
      return "measured";
    case SiteStatus::kCommissioningFailed:
      return "commissioning failed";
    case SiteStatus::kFailed:
      return "failed";
  }
  return "?";
}

std::vector<CameraCommissioning> CheckCommissioning(
    const sim::Scenario& scenario, const std::vector<SimCameraCalibration>& calibrations,
    const SitesOptions& options) {
  if (calibrations.size() != scenario.cameras.size()) {
    throw std::invalid_argument("CheckCommissioning: " + std::to_string(calibrations.size()) +
                                " calibrations for " + std::to_string(scenario.cameras.size()) +
                                " cameras");
  }
  std::vector<CameraCommissioning> out;
  for (std::size_t i = 0; i < calibrations.size(); ++i) {
    const sim::ScenarioCamera& cam = scenario.cameras[i];
    const measure::CameraCalibration& cal = calibrations[i].calibration;
    CameraCommissioning c;
    c.id = cam.id;
    c.pointing_noise_deg = PointingNoiseDeg(cam);
    double s2 = 0.0;
    for (const auto& r : cal.residuals) {
      if (r.range_m > 0.0) s2 += std::pow(r.residual_m / r.range_m, 2);
    }
    c.observations = static_cast<int>(cal.residuals.size());
    c.frames = calibrations[i].frames;
    c.residual_rms_deg =
        std::sqrt(s2 / std::max<std::size_t>(1, 2 * cal.residuals.size())) * 180.0 / M_PI;
    c.residual_rms_px = cal.rms_px;
    c.residual_ok = !cal.residuals.empty() &&
                    c.residual_rms_deg <= options.residual_factor * c.pointing_noise_deg;
    const sim::CameraTruth& t = cam.truth;
    c.parameters.push_back(Check("pan_zero_azimuth_deg", cal.mount.pan_zero_azimuth_deg,
                                 t.pan_zero_azimuth_deg, cal.StdError("pan_zero_azimuth_deg"),
                                 options.max_z, true));
    c.parameters.push_back(Check("tilt_offset_deg", cal.mount.tilt_offset_deg, t.tilt_offset_deg,
                                 cal.StdError("tilt_offset_deg"), options.max_z, false));
    c.parameters.push_back(Check("roll_deg", cal.mount.roll_deg, t.roll_deg,
                                 cal.StdError("roll_deg"), options.max_z, false));
    for (std::size_t k = 0; k < cal.parameter_names.size(); ++k) {
      if (cal.parameter_names[k].rfind("focal_scale@", 0) != 0) continue;
      c.parameters.push_back(Check(cal.parameter_names[k], cal.values[k], t.focal_scale,
                                   cal.std_errors[k], options.max_z, false));
    }
    c.offsets_ok = std::all_of(c.parameters.begin(), c.parameters.end(),
                               [](const ParameterCheck& p) { return p.ok; });
    out.push_back(std::move(c));
  }
  return out;
}

void ScoreSite(SiteResult* s) {
  s->max_area_error_pct = 0.0;
  std::vector<double> rmse, limit;
  for (const FrameScore& f : s->frames) {
    s->max_area_error_pct = std::max(
        s->max_area_error_pct, 100.0 * f.area_abs_error_m2 / std::max(s->reservoir_area_m2, 1e-9));
    if (f.edge_samples > 0) {
      rmse.push_back(f.edge_rmse_m);
      limit.push_back(f.edge_ptz_limit_m);
    }
  }
  s->edge_scored = !rmse.empty();
  s->median_edge_rmse_m = Median(rmse);
  s->median_edge_ptz_limit_m = Median(limit);
  s->edge_ok = s->edge_scored && s->median_edge_rmse_m <= s->median_edge_ptz_limit_m;
  s->commissioning_ok = !s->cameras.empty() && std::all_of(s->cameras.begin(), s->cameras.end(),
                                                           [](const CameraCommissioning& c) {
                                                             return c.residual_ok && c.offsets_ok;
                                                           });
}

SiteResult RunSite(unsigned seed, const SitesOptions& options, const SiteSource& source) {
  const auto t0 = std::chrono::steady_clock::now();
  SiteResult site;
  site.seed = seed;
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  sim::Scenario scenario;
  try {
    const nlohmann::json doc = source ? source(seed) : sim::GenerateSite(seed, options.generator);
    scenario = sim::ParseScenario(doc.dump(), "generated-" + std::to_string(seed));
    site.geometry = GeometryOf(scenario, doc);
    site.reservoir_area_m2 = site.geometry.reservoir_area_m2;
  } catch (const std::exception& e) {
    site.status = SiteStatus::kFailed;
    site.failure = std::string("site generation: ") + e.what();
    site.seconds = elapsed();
    return site;
  }
  try {
    const AccuracyReport report = RunAccuracy(scenario, options.accuracy);
    site.reservoir_area_m2 = report.reservoir_area_m2;
    site.frames = report.frames;
    site.stations = static_cast<int>(report.plan.stations.size());
    site.cameras = CheckCommissioning(scenario, report.calibrations, options);
    site.status = SiteStatus::kMeasured;
  } catch (const measure::GcpSurveyError& e) {
    site.status = SiteStatus::kCommissioningFailed;
    site.failure = e.what();
  } catch (const std::exception& e) {
    site.status = SiteStatus::kFailed;
    site.failure = e.what();
  }
  ScoreSite(&site);
  site.seconds = elapsed();
  return site;
}

std::vector<SiteResult> RunSites(const SitesOptions& options, const SiteSource& source,
                                 const std::function<void(const SiteResult&)>& on_done) {
  options.Check();
  std::vector<SiteResult> results(options.sites);
  std::atomic<int> next{0};
  std::mutex done_mutex;
  auto worker = [&] {
    for (int i = next++; i < options.sites; i = next++) {
      results[i] = RunSite(options.first_seed + static_cast<unsigned>(i), options, source);
      if (on_done) {
        std::lock_guard<std::mutex> lock(done_mutex);
        on_done(results[i]);
      }
    }
  };
  const int n = std::min(options.jobs, options.sites);
  if (n == 1) {
    worker();
    return results;
  }
  std::vector<std::thread> pool;
  for (int j = 0; j < n; ++j) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  return results;
}

SitesSummary SummarizeSites(const std::vector<SiteResult>& sites, const SitesOptions& options) {
  SitesSummary s;
  s.sites = static_cast<int>(sites.size());
  std::vector<double> area;
  int failed = 0, measured_without_edge = 0;
  for (const SiteResult& r : sites) {
    if (r.status != SiteStatus::kMeasured) {
      // A site that failed after its survey solved is not counted as commissioned: its
      // survey's result is not kept (conservative).
      ++failed;
      continue;
    }
    ++s.measured;
    ++s.commissioned;
    if (r.commissioning_ok) ++s.commissioning_on_target;
    for (const FrameScore& f : r.frames) {
      const double pct = 100.0 * f.area_abs_error_m2 / std::max(r.reservoir_area_m2, 1e-9);
      area.push_back(pct);
      ++s.epochs;
      if (pct <= options.area_target_pct) ++s.epochs_area_ok;
      if (area.size() == 1 || pct > s.worst_area_error_pct) {
        s.worst_area_error_pct = pct;
        s.worst_area_seed = r.seed;
      }
    }
    if (r.edge_scored) {
      ++s.edge_sites;
      if (r.edge_ok) ++s.edge_ok_sites;
    } else {
      ++measured_without_edge;
    }
  }
  s.median_area_error_pct = Median(area);
  const int edge_denominator = s.sites - measured_without_edge;
  s.edge_ok_share =
      edge_denominator > 0 ? static_cast<double>(s.edge_ok_sites) / edge_denominator : 0.0;
  s.commissioned_share = s.sites > 0 ? static_cast<double>(s.commissioned) / s.sites : 0.0;
  s.commissioning_on_target_share =
      s.sites > 0 ? static_cast<double>(s.commissioning_on_target) / s.sites : 0.0;
  s.area_target_met = failed == 0 && s.epochs > 0 && s.epochs_area_ok == s.epochs;
  s.edge_target_met = edge_denominator > 0 && s.edge_ok_share >= options.edge_share_target;
  s.commissioning_target_met = s.sites > 0 && s.commissioning_on_target == s.sites;
  return s;
}

std::string SiteTable(const SiteResult& s, const SitesOptions& options) {
  std::string out;
  char line[400];
  const SiteGeometry& g = s.geometry;
  std::snprintf(line, sizeof line,
                "site %u: %s; %.0f m across, %.0f m2, %s, %s, baseline %.1f m, %d GCPs, %zu "
                "epochs, %.0f s\n",
                s.seed, SiteStatusName(s.status), g.across_m, g.reservoir_area_m2,
                g.convex ? "convex" : "not convex", g.layout.c_str(), g.baseline_m, g.gcps,
                g.epochs.size(), s.seconds);
  out += line;
  for (std::size_t c = 0; c < g.camera_ids.size(); ++c) {
    std::snprintf(line, sizeof line, "  %s: height %.1f m, pan zero %.2f deg\n",
                  g.camera_ids[c].c_str(), g.heights_m[c], g.pan_zero_deg[c]);
    out += line;
  }
  if (s.status != SiteStatus::kMeasured) {
    out += "  reason: " + s.failure + "\n";
    return out;
  }
  for (const auto& c : s.cameras) {
    std::snprintf(line, sizeof line,
                  "  %s commissioning: residual %.4f deg (%.2f px) vs %.1f x noise %.4f = %.4f "
                  "deg: %s; offsets:",
                  c.id.c_str(), c.residual_rms_deg, c.residual_rms_px, options.residual_factor,
                  c.pointing_noise_deg, options.residual_factor * c.pointing_noise_deg,
                  c.residual_ok ? "ok" : "OVER");
    out += line;
    for (const auto& p : c.parameters) {
      std::snprintf(line, sizeof line, " %s %.4f (truth %.4f, se %.4f, z %.1f%s)", p.name.c_str(),
                    p.solved, p.truth, p.std_error, p.z, p.ok ? "" : " OVER");
      out += line;
    }
    out += "\n";
  }
  std::snprintf(line, sizeof line, "  %-22s %-22s %7s %8s %8s %8s %6s\n", "from", "kind", "err%",
                "rmse_m", "p95_m", "ptzlim_m", "cover");
  out += line;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    const FrameScore& f = s.frames[k];
    const std::string kind = k < g.epochs.size() ? g.epochs[k] : "";
    const double pct = 100.0 * f.area_abs_error_m2 / std::max(s.reservoir_area_m2, 1e-9);
    std::snprintf(line, sizeof line, "  %-22s %-22s %7.3f%s %8.3f %8.3f %8.3f %6.3f\n",
                  f.from.c_str(), kind.c_str(), pct, pct <= options.area_target_pct ? " " : "!",
                  f.edge_samples > 0 ? f.edge_rmse_m : std::nan(""),
                  f.edge_samples > 0 ? f.edge_p95_m : std::nan(""), f.edge_ptz_limit_m, f.coverage);
    out += line;
  }
  std::snprintf(line, sizeof line,
                "  max area error %.3f %%; median edge RMSE %.3f m vs PTZ limit %.3f m: %s; "
                "commissioning %s; %d stations\n",
                s.max_area_error_pct, s.median_edge_rmse_m, s.median_edge_ptz_limit_m,
                !s.edge_scored ? "no edge"
                : s.edge_ok    ? "ok"
                               : "OVER",
                s.commissioning_ok ? "on target" : "OFF TARGET", s.stations);
  out += line;
  return out;
}

std::string SitesSummaryTable(const std::vector<SiteResult>& sites, const SitesOptions& options) {
  const SitesSummary s = SummarizeSites(sites, options);
  std::string out;
  char line[400];
  std::snprintf(line, sizeof line, "%-6s %-21s %7s %6s %5s %-8s %7s %7s %7s %-6s %6s\n", "seed",
                "status", "across", "base", "n_ep", "commiss", "maxerr%", "rmse_m", "ptzl_m",
                "edge", "sec");
  out += line;
  for (const SiteResult& r : sites) {
    std::snprintf(line, sizeof line,
                  "%-6u %-21s %7.0f %6.1f %5zu %-8s %7.3f %7.3f %7.3f %-6s %6.0f\n", r.seed,
                  SiteStatusName(r.status), r.geometry.across_m, r.geometry.baseline_m,
                  r.frames.size(),
                  r.status != SiteStatus::kMeasured ? "-"
                  : r.commissioning_ok              ? "ok"
                                                    : "off",
                  r.max_area_error_pct, r.median_edge_rmse_m, r.median_edge_ptz_limit_m,
                  r.status != SiteStatus::kMeasured ? "-"
                  : !r.edge_scored                  ? "none"
                  : r.edge_ok                       ? "ok"
                                                    : "over",
                  r.seconds);
    out += line;
  }
  std::snprintf(line, sizeof line,
                "summary over %d sites (simulation seed %u): %d measured; area error worst %.3f "
                "%% (site %u), median %.3f %% over %d epochs, %d of them <= %.2f %%: %s\n",
                s.sites, options.accuracy.seed, s.measured, s.worst_area_error_pct,
                s.worst_area_seed, s.median_area_error_pct, s.epochs, s.epochs_area_ok,
                options.area_target_pct, s.area_target_met ? "met" : "NOT met");
  out += line;
  std::snprintf(line, sizeof line,
                "  median edge RMSE <= PTZ limit on %d of %d sites with an edge (share %.2f, "
                "target %.2f): %s\n",
                s.edge_ok_sites, s.sites - (s.measured - s.edge_sites), s.edge_ok_share,
                options.edge_share_target, s.edge_target_met ? "met" : "NOT met");
  out += line;
  std::snprintf(line, sizeof line,
                "  commissioned %d of %d (share %.2f), within the residual and 3-sigma targets %d "
                "(share %.2f): %s\n",
                s.commissioned, s.sites, s.commissioned_share, s.commissioning_on_target,
                s.commissioning_on_target_share, s.commissioning_target_met ? "met" : "NOT met");
  out += line;
  for (const SiteResult& r : sites) {
    if (r.status != SiteStatus::kMeasured) {
      out += "  site " + std::to_string(r.seed) + " " + SiteStatusName(r.status) + ": " +
             r.failure + "\n";
    }
  }
  return out;
}

nlohmann::json SitesJson(const std::vector<SiteResult>& sites, const SitesOptions& options) {
  const SitesSummary s = SummarizeSites(sites, options);
  nlohmann::json results = nlohmann::json::array();
  for (const SiteResult& r : sites) results.push_back(SiteJson(r));
  return {{"first_seed", options.first_seed},
          {"sites", options.sites},
          {"simulation_seed", options.accuracy.seed},
          {"method", measure::PipelineMethodName(options.accuracy.method)},
          {"targets",
           {{"residual_factor", options.residual_factor},
            {"max_z", options.max_z},
            {"area_error_pct", options.area_target_pct},
            {"edge_share", options.edge_share_target}}},
          {"results", results},
          {"summary",
           {{"sites", s.sites},
            {"measured", s.measured},
            {"commissioned", s.commissioned},
            {"commissioning_on_target", s.commissioning_on_target},
            {"epochs", s.epochs},
            {"epochs_area_ok", s.epochs_area_ok},
            {"worst_area_error_pct", s.worst_area_error_pct},
            {"worst_area_seed", s.worst_area_seed},
            {"median_area_error_pct", s.median_area_error_pct},
            {"edge_sites", s.edge_sites},
            {"edge_ok_sites", s.edge_ok_sites},
            {"edge_ok_share", s.edge_ok_share},
            {"commissioned_share", s.commissioned_share},
            {"commissioning_on_target_share", s.commissioning_on_target_share},
            {"area_target_met", s.area_target_met},
            {"edge_target_met", s.edge_target_met},
            {"commissioning_target_met", s.commissioning_target_met}}}};
}

}  // namespace icewatch::bench
