#include "tools/camsim/render_command.h"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <set>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "sim/ptz_mechanics.h"
#include "sim/renderer.h"
#include "sim/scenario.h"
#include "tools/common/args.h"

namespace icewatch::tools {
namespace {

constexpr const char* kUsage =
    "usage: icewatch-camsim render --scenario FILE --camera ID --pan DEG --tilt DEG --zoom Z\n"
    "                              --time ISO [--image OUT.png] [--truth-mask MASK.png]\n"
    "                              [--exact] [--no-jpeg] [--seed N]\n"
    "  Renders one frame at a reported pose. --exact leaves out the per-move pointing error,\n"
    "  backlash, wind and sensor noise (mount offsets, focal scale, distortion still apply).\n"
    "  Truth mask codes: 0 sky, 1 land, 2 water, 3 ice. Prints JSON with the true pointing.\n";

int Run(const std::vector<std::string>& argv) {
  const Args args(argv, {"exact", "no-jpeg"});
  if (args.HelpRequested()) {
    std::cout << kUsage;
    return 0;
  }
  args.RejectUnknown({"scenario", "camera", "pan", "tilt", "zoom", "time", "image", "truth-mask",
                      "exact", "no-jpeg", "seed", "help"});
  if (!args.positional().empty()) {
    throw UsageError("unexpected argument '" + args.positional().front() + "'");
  }
  const std::string scenario_path = args.Str("scenario");
  const std::string camera_id = args.Str("camera");
  sim::PtzPose reported;
  reported.pan_deg = args.Num("pan");
  reported.tilt_deg = args.Num("tilt");
  reported.zoom = args.Num("zoom");
  const std::string time_iso = args.Str("time");
  const bool exact = args.Flag("exact");
  const long seed_arg = args.Int("seed", -1);

  sim::Clock::time_point t;
  try {
    t = sim::ParseIsoTime(time_iso);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--time: ") + e.what());
  }
  if (reported.zoom < 0.0 || reported.zoom > 1.0) {
    throw UsageError("--zoom: expected 0..1, got " + std::to_string(reported.zoom));
  }
  if (reported.pan_deg < -360.0 || reported.pan_deg > 360.0) {
    throw UsageError("--pan: expected -360..360 degrees, got " + std::to_string(reported.pan_deg));
  }
  sim::Scenario scenario;
  try {
    scenario = sim::LoadScenario(scenario_path);
  } catch (const sim::ScenarioError& e) {
    throw UsageError(std::string("--scenario: ") + e.what());
  }
  const sim::ScenarioCamera* camera = scenario.FindCamera(camera_id);
  if (!camera) {
    std::string ids;
    for (const auto& c : scenario.cameras) ids += (ids.empty() ? "" : ", ") + c.id;
    throw UsageError("--camera: no camera '" + camera_id + "' in " + scenario_path +
                     " (has: " + ids + ")");
  }
  if (reported.tilt_deg < camera->ptz.tilt_min_deg || reported.tilt_deg > camera->ptz.tilt_max_deg) {
    throw UsageError("--tilt: " + std::to_string(reported.tilt_deg) + " is outside the tilt range [" +
                     std::to_string(camera->ptz.tilt_min_deg) + ", " +
                     std::to_string(camera->ptz.tilt_max_deg) + "] of " + camera_id);
  }
  const unsigned seed = seed_arg >= 0 ? static_cast<unsigned>(seed_arg) : camera->seed;

  // The head's error at t: one move from home to the reported pose, finished a minute before.
  sim::PointingError error;
  if (!exact) {
    sim::PtzMechanics head(*camera, seed);
    head.Command(reported, t - std::chrono::seconds(60));
    error = head.StateAt(t).error;
  }
  const sim::TruePointing pointing = sim::TruePointingFor(*camera, reported, error);

  sim::RenderOptions options;
  options.noise = !exact;
  options.jpeg = !args.Flag("no-jpeg");
  options.noise_seed = seed;
  const auto image_path = args.OptStr("image");
  const auto mask_path = args.OptStr("truth-mask");
  options.truth_mask = true;
  const sim::Renderer renderer(scenario, options);
  const sim::RenderedFrame frame = renderer.Render(*camera, pointing, t);

  if (image_path && !cv::imwrite(*image_path, frame.image)) {
    std::cerr << "render: cannot write --image " << *image_path << "\n";
    return 1;
  }
  if (mask_path && !cv::imwrite(*mask_path, frame.truth_mask)) {
    std::cerr << "render: cannot write --truth-mask " << *mask_path << "\n";
    return 1;
  }
  int counts[4] = {0, 0, 0, 0};
  for (int v = 0; v < frame.truth_mask.rows; ++v) {
    const auto* m = frame.truth_mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < frame.truth_mask.cols; ++u) ++counts[m[u] & 3];
  }
  const double total = static_cast<double>(frame.truth_mask.total());
  nlohmann::json out;
  out["camera"] = camera_id;
  out["time"] = sim::FormatIsoTime(t);
  out["exact"] = exact;
  out["reported"] = {{"pan_deg", reported.pan_deg}, {"tilt_deg", reported.tilt_deg},
                     {"zoom", reported.zoom}};
  out["pointing_error"] = {{"pan_deg", error.pan_deg}, {"tilt_deg", error.tilt_deg}};
  out["true_pointing"] = {{"azimuth_deg", pointing.azimuth_deg},
                          {"depression_deg", pointing.depression_deg},
                          {"roll_deg", pointing.roll_deg},
                          {"zoom", pointing.zoom}};
  const sim::TrueIntrinsics k = sim::TrueIntrinsicsAt(*camera, pointing.zoom);
  out["true_intrinsics"] = {{"f_px", k.f_px}, {"cx", k.cx}, {"cy", k.cy}, {"k1", k.k1},
                            {"k2", k.k2}};
  out["ice_epoch"] = frame.ice_epoch >= 0 ? nlohmann::json(scenario.ice[frame.ice_epoch].from_iso)
                                          : nlohmann::json(nullptr);
  out["mask_fractions"] = {{"sky", counts[0] / total}, {"land", counts[1] / total},
                           {"water", counts[2] / total}, {"ice", counts[3] / total}};
  if (image_path) out["image"] = *image_path;
  if (mask_path) out["truth_mask"] = *mask_path;
  std::cout << out.dump() << "\n";
  return 0;
}

}  // namespace

int RunRenderCommand(const std::vector<std::string>& args) {
  try {
    return Run(args);
  } catch (const UsageError& e) {
    std::cerr << "render: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "render: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace icewatch::tools
