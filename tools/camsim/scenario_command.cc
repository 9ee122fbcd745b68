#include "tools/camsim/scenario_command.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "sim/scenario.h"
#include "sim/site_generator.h"
#include "tools/common/args.h"

namespace icewatch::tools {
namespace {

constexpr const char* kUsage =
    "usage: icewatch-camsim scenario --random --seed N --out FILE [--perfect-survey]\n"
    "                                [--min-across M] [--max-across M]\n"
    "  Writes a generated icewatch-scenario/1 site (docs/site-generator.md), the same for the\n"
    "  same seed, checks that it loads, and prints its summary as JSON. --perfect-survey leaves\n"
    "  out the survey's imperfections (true waterline, water level, RTK error, lens k1).\n";

// The figures a reader wants first: extent, baseline, heights, pan zeros, GCPs, epochs.
nlohmann::json Summary(const sim::Scenario& s, const nlohmann::json& site) {
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : s.cameras) {
    cams.push_back({{"id", c.id},
                    {"height_m", c.enu.z() - s.surface_up_m},
                    {"pan_zero_azimuth_deg", c.truth.pan_zero_azimuth_deg},
                    {"tilt_offset_deg", c.truth.tilt_offset_deg},
                    {"repeatability_deg", c.ptz.repeatability_deg}});
  }
  const auto& g = site["generator"];
  return {{"name", s.name},
          {"across_m", g["across_m"]},
          {"reservoir_area_m2", s.reservoir_area_m2.value_or(0.0)},
          {"convex", g["convex"]},
          {"layout", g["layout"]},
          {"baseline_m", g["baseline_m"]},
          {"cameras", cams},
          {"gcps", s.gcps.size()},
          {"landmarks", s.landmarks.size()},
          {"epochs", g["epochs"]}};
}

int Run(const std::vector<std::string>& argv) {
  const Args args(argv, {"random", "perfect-survey"});
  if (args.HelpRequested()) {
    std::cout << kUsage;
    return 0;
  }
  args.RejectUnknown(
      {"random", "seed", "out", "perfect-survey", "min-across", "max-across", "help"});
  if (!args.positional().empty()) {
    throw UsageError("unexpected argument '" + args.positional().front() + "'");
  }
  if (!args.Flag("random")) throw UsageError("--random is required (the only source of sites)");
  if (!args.Has("seed")) throw UsageError("--seed: missing");
  const double seed = args.Num("seed");
  if (seed < 0 || seed > 4294967295.0 || seed != std::floor(seed)) {
    throw UsageError("--seed: expected an integer in 0..4294967295, got " + args.Str("seed"));
  }
  const std::string out = args.Str("out");
  sim::SiteGeneratorOptions options;
  options.survey_imperfections = !args.Flag("perfect-survey");
  options.min_across_m = args.Num("min-across", options.min_across_m);
  options.max_across_m = args.Num("max-across", options.max_across_m);
  try {
    options.Check();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--min-across/--max-across: ") + e.what());
  }
  const nlohmann::json site = sim::GenerateSite(static_cast<unsigned>(seed), options);
  {
    std::ofstream f(out, std::ios::binary | std::ios::trunc);
    f << site.dump(1) << "\n";
    if (!f) {
      std::cerr << "scenario: cannot write --out " << out << "\n";
      return 1;
    }
  }
  sim::Scenario loaded;
  try {
    loaded = sim::LoadScenario(out);
  } catch (const sim::ScenarioError& e) {
    std::cerr << "scenario: the generated site does not load back: " << e.what() << "\n";
    return 1;
  }
  nlohmann::json summary = Summary(loaded, site);
  summary["out"] = out;
  std::cout << summary.dump() << "\n";
  return 0;
}

}  // namespace

int RunScenarioCommand(const std::vector<std::string>& args) {
  try {
    return Run(args);
  } catch (const UsageError& e) {
    std::cerr << "scenario: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "scenario: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace icewatch::tools
