// icewatch calibrate: per-camera calibration from ground control points by Levenberg-Marquardt.
//   --scenario F: simulated site; the GCP targets are found in frames rendered through the sim
//                 mechanics and renderer (only what a user knows of the site is used), by the
//                 survey `icewatch commission` runs over the network (measure/gcp_survey.h):
//                 no prior on the heads' pan zero.
//   --config F --observations OBS.json: a real site; OBS holds clicked or detected GCP pixels at
//                 known (reported) PTZ positions.
// Prints the solved parameters with standard errors and the residual of every GCP in px and m;
// --out writes the calibration file the daemon loads (icewatch-calibration/1).
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "bench/sim_calibration.h"
#include "measure/calibration.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {

namespace {

constexpr const char* kUsage =
    "usage: icewatch calibrate --scenario F [--seed N] [--out calibration.json]\n"
    "       icewatch calibrate --config SITE.json --observations OBS.json [--out F]\n"
    "  SITE.json: {\"cameras\": [{\"id\", \"enu\": [e,n,u], \"sensor\": {\"width\", \"height\",\n"
    "              \"pixel_um\"}, \"lens\": {\"zoom_curve_mm\", \"k1\", \"k2\"}}],\n"
    "              \"gcps\": [{\"id\", \"enu\": [e,n,u]}]}  (a scenario file also works)\n"
    "  OBS.json:  {\"observations\": [{\"camera\", \"gcp\", \"pixel\": [u,v], \"pan_deg\",\n"
    "              \"tilt_deg\", \"zoom\"}]}\n";

nlohmann::json ReadJson(const std::string& path, const char* arg) {
  std::ifstream in(path);
  if (!in) throw tools::UsageError(std::string("--") + arg + " " + path + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw tools::UsageError(std::string("--") + arg + " " + path + ": invalid JSON: " + e.what());
  }
}

const nlohmann::json& Field(const nlohmann::json& j, const std::string& key,
                            const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw tools::UsageError(where + "." + key + ": missing");
  return j[key];
}

double NumAt(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto& v = Field(j, key, where);
  if (!v.is_number()) throw tools::UsageError(where + "." + key + ": must be a number");
  return v.get<double>();
}

Eigen::Vector3d Vec3At(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto& v = Field(j, key, where);
  if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
      !v[2].is_number()) {
    throw tools::UsageError(where + "." + key + ": must be [e, n, u] numbers");
  }
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

measure::Curve CurveAt(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const auto& v = Field(j, key, where);
  measure::Curve c;
  if (!v.is_array() || v.empty()) throw tools::UsageError(where + "." + key + ": must be [[x, y]...]");
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_array() || v[i].size() != 2 || !v[i][0].is_number() || !v[i][1].is_number()) {
      throw tools::UsageError(where + "." + key + "[" + std::to_string(i) + "]: must be [x, y]");
    }
    c.emplace_back(v[i][0].get<double>(), v[i][1].get<double>());
  }
  return c;
}

void PrintCalibration(const std::string& id, const measure::CameraCalibration& c) {
  std::printf("camera %s: %zu observations, rms %.2f px / %.3f m, sigma0 %.2f, %d iterations%s\n",
              id.c_str(), c.residuals.size(), c.rms_px, c.rms_m, c.sigma0, c.iterations,
              c.converged ? "" : " (NOT converged)");
  for (std::size_t i = 0; i < c.parameter_names.size(); ++i) {
    std::printf("  %-28s %12.5f +- %.5f\n", c.parameter_names[i].c_str(), c.values[i],
                c.std_errors[i]);
  }
  std::printf("  %-8s %6s %9s %9s %8s %8s %8s\n", "gcp", "zoom", "du_px", "dv_px", "|d|_px",
              "d_m", "range_m");
  for (const auto& r : c.residuals) {
    std::printf("  %-8s %6.3f %9.2f %9.2f %8.2f %8.3f %8.1f\n", r.gcp_id.c_str(), r.zoom,
                r.residual_px.x(), r.residual_px.y(), r.residual_px_norm, r.residual_m, r.range_m);
  }
}

void WriteOut(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("--out " + path + ": cannot open for writing");
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("--out " + path + ": write failed");
}

int RunFromScenario(const tools::Args& args) {
  const std::string path = args.Str("scenario");
  sim::Scenario scenario;
  try {
    scenario = sim::LoadScenario(path);
  } catch (const sim::ScenarioError& e) {
    throw tools::UsageError(std::string("--scenario: ") + e.what());
  }
  const long seed = args.Int("seed", 1);
  if (seed < 0) throw tools::UsageError("--seed must be >= 0");
  const bench::SiteKnowledge site = bench::SiteKnowledgeFromScenario(scenario);
  sim::RenderOptions ro;
  ro.truth_mask = false;
  ro.noise_seed = static_cast<unsigned>(seed);
  const sim::Renderer renderer(scenario, ro);
  std::vector<bench::SimCamera> cams;
  const auto start = scenario.ice.empty() ? sim::Clock::time_point{} : scenario.ice.front().from;
  for (std::size_t i = 0; i < scenario.cameras.size(); ++i) {
    cams.emplace_back(scenario.cameras[i], renderer,
                      static_cast<unsigned>(seed) * 7919u + static_cast<unsigned>(i) * 104729u + 1u,
                      sim::PtzMechanics::Options{}, start);
  }
  // No prior on the heads' pan zero: the survey sweeps the pan circle first (progress on stderr).
  const auto results = bench::CalibrateSimCameras(
      site, cams, bench::SimCalibrationOptions{},
      [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
  for (const auto& r : results) {
    std::printf("[%d frames (%d of %zu sweep frames), %d without the aimed-at marker; coarse "
                "mount pan zero %.2f tilt offset %.2f from %d GCPs]\n",
                r.frames, r.sweep_frames, r.sweep.poses.size(), r.missed,
                r.coarse.mount.pan_zero_azimuth_deg, r.coarse.mount.tilt_offset_deg, r.coarse.gcps);
    PrintCalibration(r.camera_id, r.calibration);
  }
  if (auto out = args.OptStr("out")) WriteOut(*out, bench::CalibrationFileJson(results));
  return 0;
}

int RunFromObservations(const tools::Args& args) {
  const std::string cfg_path = args.Str("config");
  const std::string obs_path = args.Str("observations");
  const nlohmann::json cfg = ReadJson(cfg_path, "config");
  const nlohmann::json obs = ReadJson(obs_path, "observations");
  struct Cam {
    Eigen::Vector3d enu;
    measure::LensDatasheet lens;
  };
  std::map<std::string, Cam> cams;
  const auto& jc = Field(cfg, "cameras", cfg_path);
  if (!jc.is_array()) throw tools::UsageError(cfg_path + ".cameras: must be an array");
  for (std::size_t i = 0; i < jc.size(); ++i) {
    const std::string w = cfg_path + ".cameras[" + std::to_string(i) + "]";
    Cam c;
    const auto& id = Field(jc[i], "id", w);
    if (!id.is_string()) throw tools::UsageError(w + ".id: must be a string");
    c.enu = Vec3At(jc[i], "enu", w);
    const auto& sensor = Field(jc[i], "sensor", w);
    c.lens.width = static_cast<int>(NumAt(sensor, "width", w + ".sensor"));
    c.lens.height = static_cast<int>(NumAt(sensor, "height", w + ".sensor"));
    c.lens.pixel_um = NumAt(sensor, "pixel_um", w + ".sensor");
    const auto& lens = Field(jc[i], "lens", w);
    c.lens.zoom_curve_mm = CurveAt(lens, "zoom_curve_mm", w + ".lens");
    c.lens.k1 = lens.contains("k1") ? CurveAt(lens, "k1", w + ".lens") : measure::Curve{{0, 0}};
    c.lens.k2 = lens.contains("k2") ? CurveAt(lens, "k2", w + ".lens") : measure::Curve{{0, 0}};
    try {
      c.lens.Check();
    } catch (const std::invalid_argument& e) {
      throw tools::UsageError(w + ".lens: " + e.what());
    }
    cams[id.get<std::string>()] = c;
  }
  std::map<std::string, Eigen::Vector3d> gcps;
  const auto& jg = Field(cfg, "gcps", cfg_path);
  if (!jg.is_array()) throw tools::UsageError(cfg_path + ".gcps: must be an array");
  for (std::size_t i = 0; i < jg.size(); ++i) {
    const std::string w = cfg_path + ".gcps[" + std::to_string(i) + "]";
    const auto& id = Field(jg[i], "id", w);
    if (!id.is_string()) throw tools::UsageError(w + ".id: must be a string");
    gcps[id.get<std::string>()] = Vec3At(jg[i], "enu", w);
  }
  std::map<std::string, std::vector<measure::GcpObservation>> by_cam;
  const auto& jo = Field(obs, "observations", obs_path);
  if (!jo.is_array()) throw tools::UsageError(obs_path + ".observations: must be an array");
  for (std::size_t i = 0; i < jo.size(); ++i) {
    const std::string w = obs_path + ".observations[" + std::to_string(i) + "]";
    const auto& cam = Field(jo[i], "camera", w);
    const auto& gcp = Field(jo[i], "gcp", w);
    if (!cam.is_string() || !cams.count(cam.get<std::string>())) {
      throw tools::UsageError(w + ".camera: not a camera of " + cfg_path);
    }
    if (!gcp.is_string() || !gcps.count(gcp.get<std::string>())) {
      throw tools::UsageError(w + ".gcp: not a GCP of " + cfg_path);
    }
    const auto& px = Field(jo[i], "pixel", w);
    if (!px.is_array() || px.size() != 2 || !px[0].is_number() || !px[1].is_number()) {
      throw tools::UsageError(w + ".pixel: must be [u, v] numbers");
    }
    measure::GcpObservation o;
    o.gcp_id = gcp.get<std::string>();
    o.gcp_in_enu = gcps[o.gcp_id];
    o.pixel = Eigen::Vector2d(px[0].get<double>(), px[1].get<double>());
    o.pan_deg = NumAt(jo[i], "pan_deg", w);
    o.tilt_deg = NumAt(jo[i], "tilt_deg", w);
    o.zoom = NumAt(jo[i], "zoom", w);
    if (o.zoom < 0.0 || o.zoom > 1.0) throw tools::UsageError(w + ".zoom: must be in [0, 1]");
    by_cam[cam.get<std::string>()].push_back(o);
  }
  nlohmann::json file;
  file["format"] = "icewatch-calibration/1";
  file["cameras"] = nlohmann::json::object();
  for (const auto& [id, list] : by_cam) {
    measure::CameraCalibration solved;
    try {
      solved = measure::CalibrateCamera(cams[id].enu, cams[id].lens, list);
    } catch (const std::invalid_argument& e) {
      throw tools::UsageError("camera " + id + ": " + e.what());
    }
    PrintCalibration(id, solved);
    file["cameras"][id] = measure::CalibrationToJson(solved);
  }
  if (auto out = args.OptStr("out")) WriteOut(*out, file);
  return 0;
}

}  // namespace

int RunCalibrate(const Argv& argv) {
  const tools::Args args(argv, {"help"});
  if (args.HelpRequested()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  args.RejectUnknown({"help", "scenario", "seed", "out", "config", "observations"});
  if (args.Has("scenario") == args.Has("config")) {
    throw tools::UsageError("calibrate: give either --scenario or --config with --observations");
  }
  return args.Has("scenario") ? RunFromScenario(args) : RunFromObservations(args);
}

}  // namespace icewatch::cli
