// icewatch range mono|stereo: the study's ranging formulas and the exact models, as JSON.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "measure/mono_ranging.h"
#include "measure/ptz_pose.h"
#include "measure/stereo.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {
namespace {

using measure::DegToRad;
using measure::RadToDeg;
using tools::UsageError;

constexpr const char* kHelp = R"(usage: icewatch range mono --height H --depression DEG
                            [--v V --u U --fx FX --fy FY --cx CX --cy CY]
                            [--model exact|seed] [--roll-deg R] [--sigma-deg S]
       icewatch range stereo --baseline D --alpha DEG --beta DEG [--sigma-deg S]

mono: ground distance Y (along the optical axis' azimuth) and lateral offset X (to the right)
  of a pixel, for a camera H metres above the surface whose optical axis looks DEG below the
  horizon. Without a pixel, the principal ray. --model exact (default): the exact ray model
  (image v down, OpenCV convention; optional --roll-deg). --model seed: the study's formulas
  Y = H / tan(alpha - atan((v - v0)/fy)),
  X = (u - u0) H / (sqrt(fx^2 + (v - v0)^2) sin(alpha - atan((v - v0)/fy))),
  taken literally (the study measures v - v0 positive above the centre). --sigma-deg: pointing
  noise for range_sigma_m (default 0.1).
stereo: law of sines over a baseline D with interior angles alpha (at the first camera) and
  beta (at the second): ranges, intersection angle gamma, and the DRMS bound for bearing noise
  --sigma-deg (default 0.1) on both cameras. Output JSON on stdout.
)";

double Positive(const tools::Args& a, const std::string& name) {
  const double v = a.Num(name);
  if (!(v > 0.0)) throw UsageError("--" + name + ": must be > 0, got " + a.Str(name));
  return v;
}

// Rounds to a decimal unit (1e-4 ...) so that JSON shows the short decimal form.
double Round(double v, double unit) {
  const double scale = std::round(1.0 / unit);
  return std::round(v * scale) / scale;
}

int RunMono(const tools::Args& a) {
  a.RejectUnknown(
      {"height", "depression", "u", "v", "fx", "fy", "cx", "cy", "model", "roll-deg", "sigma-deg"});
  const double height = Positive(a, "height");
  const double depression_deg = a.Num("depression");
  if (depression_deg <= -90.0 || depression_deg >= 90.0) {
    throw UsageError("--depression: must be in (-90, 90) degrees, got " + a.Str("depression"));
  }
  const std::string model = a.Str("model", "exact");
  if (model != "exact" && model != "seed") {
    throw UsageError("--model: expected 'exact' or 'seed', got '" + model + "'");
  }
  const bool has_pixel = a.Has("u") || a.Has("v");
  if (has_pixel && !a.Has("fx") && !a.Has("fy")) {
    throw UsageError("--fx: required with --u/--v (focal length in pixels)");
  }
  const double fx = a.Has("fx") ? Positive(a, "fx") : (a.Has("fy") ? Positive(a, "fy") : 1000.0);
  const double fy = a.Has("fy") ? Positive(a, "fy") : fx;
  const double cx = a.Num("cx", 959.5);
  const double cy = a.Num("cy", 539.5);
  const double u = a.Num("u", cx);
  const double v = a.Num("v", cy);
  const double sigma_deg = a.Num("sigma-deg", 0.1);
  if (sigma_deg < 0) throw UsageError("--sigma-deg: must be >= 0, got " + a.Str("sigma-deg"));
  const double roll_deg = a.Num("roll-deg", 0.0);
  if (model == "seed" && a.Has("roll-deg")) {
    throw UsageError("--roll-deg: only with --model exact (the seed formulas have no roll)");
  }

  measure::MonoRange r;
  if (model == "seed") {
    measure::SeedRangingInput in;
    in.height_m = height;
    in.depression_rad = DegToRad(depression_deg);
    in.u = u;
    in.v = v;
    in.cx = cx;
    in.cy = cy;
    in.fx = fx;
    in.fy = fy;
    r = measure::SeedMonoRange(in);
  } else {
    measure::CameraView view;
    view.center_in_enu = {0.0, 0.0, height};
    view.angles = {0.0, DegToRad(depression_deg), DegToRad(roll_deg)};
    view.intrinsics.width = static_cast<int>(std::ceil(2 * cx + 1));
    view.intrinsics.height = static_cast<int>(std::ceil(2 * cy + 1));
    view.intrinsics.fx = fx;
    view.intrinsics.fy = fy;
    view.intrinsics.cx = cx;
    view.intrinsics.cy = cy;
    r = measure::ExactMonoRange(view, {u, v}, 0.0);
  }
  if (!r.ok) {
    throw UsageError(std::string("--depression/--v: ") + r.failure + " (ray depression " +
                     std::to_string(RadToDeg(r.ray_depression_rad)) + " deg)");
  }
  const double sigma_y = measure::MonoRangeSigma(r.ground_distance_m, height, DegToRad(sigma_deg));
  nlohmann::json out = {
      {"model", model},
      {"height_m", height},
      {"depression_deg", depression_deg},
      {"ray_depression_deg", Round(RadToDeg(r.ray_depression_rad), 1e-6)},
      {"ground_distance_m", Round(r.ground_distance_m, 1e-4)},
      {"lateral_m", Round(r.lateral_m, 1e-4)},
      {"horizontal_range_m", Round(std::hypot(r.ground_distance_m, r.lateral_m), 1e-4)},
      {"sigma_deg", sigma_deg},
      {"range_sigma_m", Round(sigma_y, 1e-4)},
  };
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

int RunStereo(const tools::Args& a) {
  a.RejectUnknown({"baseline", "alpha", "beta", "sigma-deg"});
  const double baseline = Positive(a, "baseline");
  const double alpha_deg = a.Num("alpha");
  const double beta_deg = a.Num("beta");
  if (!(alpha_deg > 0.0 && alpha_deg < 180.0)) {
    throw UsageError("--alpha: interior angle must be in (0, 180) degrees, got " + a.Str("alpha"));
  }
  if (!(beta_deg > 0.0 && beta_deg < 180.0)) {
    throw UsageError("--beta: interior angle must be in (0, 180) degrees, got " + a.Str("beta"));
  }
  const double sigma_deg = a.Num("sigma-deg", 0.1);
  if (sigma_deg < 0) throw UsageError("--sigma-deg: must be >= 0, got " + a.Str("sigma-deg"));
  const auto r = measure::LawOfSines(baseline, DegToRad(alpha_deg), DegToRad(beta_deg));
  if (!r.ok) throw UsageError("--alpha/--beta: " + r.failure);
  const double drms = measure::DrmsBound(r.range_from_first_m, DegToRad(sigma_deg),
                                         r.range_from_second_m, DegToRad(sigma_deg), r.gamma_rad);
  // Target in the baseline frame: x along the baseline from the first camera, y across it.
  const double x = r.range_from_first_m * std::cos(DegToRad(alpha_deg));
  const double y = r.range_from_first_m * std::sin(DegToRad(alpha_deg));
  nlohmann::json out = {
      {"baseline_m", baseline},
      {"alpha_deg", alpha_deg},
      {"beta_deg", beta_deg},
      {"range_from_first_m", Round(r.range_from_first_m, 1e-4)},
      {"range_from_second_m", Round(r.range_from_second_m, 1e-4)},
      {"intersection_angle_deg", Round(RadToDeg(r.gamma_rad), 1e-6)},
      {"target_along_baseline_m", Round(x, 1e-4)},
      {"target_from_baseline_m", Round(y, 1e-4)},
      {"sigma_deg", sigma_deg},
      {"drms_m", Round(drms, 1e-4)},
  };
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace

int RunRange(const Argv& args) {
  const tools::Args a(args, {});
  if (a.HelpRequested()) {
    std::printf("%s", kHelp);
    return 0;
  }
  if (a.positional().size() > 1) {
    throw UsageError("unexpected argument '" + a.positional()[1] + "'");
  }
  if (a.positional().empty()) {
    throw UsageError("expected one mode, 'mono' or 'stereo' (icewatch range --help)");
  }
  const std::string& mode = a.positional()[0];
  if (mode == "mono") return RunMono(a);
  if (mode == "stereo") return RunStereo(a);
  throw UsageError("unknown mode '" + mode + "': expected 'mono' or 'stereo'");
}

}  // namespace icewatch::cli
