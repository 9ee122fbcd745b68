// icewatch bench accuracy|speed: the issue-5 benchmarks with the simulated cameras in-process.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bench/accuracy.h"
#include "bench/accuracy_sites.h"
#include "bench/accuracy_seeds.h"
#include "bench/real_images.h"
#include "bench/speed.h"
#include "measure/seg_model.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {

namespace {

constexpr const char* kUsage =
    "usage: icewatch bench accuracy (--scenario FILE [--seed N | --seeds N,M,... [--jobs J]]\n"
    "                                | --sites N --first-seed S [--seed N] [--jobs J])\n"
    "                               [--method mono|stereo|stereo-refined] [--json OUT]\n"
    "                               [--gsd M] [--shore-gsd M] [--epochs N]\n"
    "                               [--keyframes K] [--cell M] [--quiet]\n"
    "                               [--diagnostics PREFIX]  (per-epoch edge samples + raster)\n"
    "                               [--dump-frames]  (with --diagnostics: every station's frames)\n"
    "                               [--no-roll-selfcal]  (keep the GCP calibration's roll)\n"
    "                               [--no-shoreline-fit]  (poses not fitted to the shoreline)\n"
    "                               [--no-appearance-references]  (no open-water references)\n"
    "                               [--oracle-poses]  (diagnostic: true poses before the merge)\n"
    "                               [--oracle-calibration]  (diagnostic: true mount + intrinsics)\n"
    "    --seeds: one run per seed of the cameras' noise, then the worst area error and the\n"
    "    median edge RMSE over the seeds (--json: {\"seeds\", \"runs\": [...], \"summary\"});\n"
    "    --shore-gsd: the patrol's shore pass, pixel footprint along the line of sight at the\n"
    "    shore (default 0.3 m; 0: none)\n"
    "    --jobs: that many seeds at once, one thread each (needs --quiet; the same figures)\n"
    "    --sites N --first-seed S: N generated sites (seeds S..S+N-1, docs/site-generator.md),\n"
    "    each commissioned by the GCP sweep and measured end to end with simulation seed\n"
    "    --seed (default 1); per site the commissioning against the truth, the area errors and\n"
    "    the median edge RMSE against the PTZ limit, then a summary; a failed site is reported\n"
    "    and the run goes on. --jobs: sites at once. --quiet: no progress on stderr.\n"
    "       icewatch bench speed [--scenario FILE] [--repeats N] [--json OUT]\n"
    "       icewatch bench real-images --manifest FILE [--json OUT] [--overlays DIR]\n"
    "                               [--overlay-width N] [--model F.onnx]\n"
    "       icewatch bench daemon --scenario FILE [--epochs all|N|I-J|I,J] [--json OUT] ...\n"
    "                               (icewatch bench daemon --help for every option)\n"
    "  accuracy: calibration from the GCPs, a patrol planned from the shoreline, every ice epoch\n"
    "  measured with the simulated cameras and scored against the truth polygons.\n"
    "  speed: per-stage time of one station (two frames) and of a patrol's merge, one thread.\n"
    "  real-images: the segmentation on real frames listed in a manifest (bench/real_images.h\n"
    "  gives the format; bench/real_images/ice-images.json lists ../shared/ice-images): per\n"
    "  frame the ice share of the ROI, the ice IoU against a label, and the target met or not.\n"
    "  --model: the learned segmentation (measure/seg_model.h, models/README.md) in place of\n"
    "  the classical one.\n"
    "  daemon: icewatchd against icewatch-camsim (ONVIF + RTSP), one patrol per epoch: served\n"
    "  area, truth, error, sigma, coverage, patrol time, RSS, and a summary against the targets.\n";

sim::Scenario LoadScenarioArg(const tools::Args& args) {
  const std::string path = args.Str("scenario");
  try {
    return sim::LoadScenario(path);
  } catch (const sim::ScenarioError& e) {
    throw tools::UsageError(std::string("--scenario: ") + e.what());
  }
}

void WriteJson(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("--json " + path + ": cannot open for writing");
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("--json " + path + ": write failed");
}

// --seeds 1,2,3: distinct seeds >= 0; empty when not given.
std::vector<unsigned> ParseSeeds(const tools::Args& args) {
  const auto list = args.OptStr("seeds");
  if (!list) return {};
  if (args.OptStr("seed")) throw tools::UsageError("--seed and --seeds: give one of them");
  std::vector<unsigned> seeds;
  std::stringstream in(*list);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 0 || v > 1000000) {
      throw tools::UsageError("--seeds " + *list + ": '" + item +
                              "' is not a seed (integers 0..1000000, comma-separated)");
    }
    if (std::find(seeds.begin(), seeds.end(), static_cast<unsigned>(v)) != seeds.end()) {
      throw tools::UsageError("--seeds " + *list + ": seed " + item + " given twice");
    }
    seeds.push_back(static_cast<unsigned>(v));
  }
  if (seeds.empty()) throw tools::UsageError("--seeds: no seed given");
  return seeds;
}

// The options every accuracy run shares (one scenario, several seeds, generated sites).
bench::AccuracyOptions AccuracyOptionsFromArgs(const tools::Args& args) {
  bench::AccuracyOptions options;
  const std::string method = args.Str("method", "stereo-refined");
  const auto m = measure::ParsePipelineMethod(method);
  if (!m) {
    throw tools::UsageError("--method " + method + ": must be mono, stereo or stereo-refined");
  }
  options.method = *m;
  const long seed = args.Int("seed", 1);
  if (seed < 0) throw tools::UsageError("--seed must be >= 0, got " + std::to_string(seed));
  options.seed = static_cast<unsigned>(seed);
  options.gsd_m = args.Num("gsd", options.gsd_m);
  if (!(options.gsd_m > 0.0)) throw tools::UsageError("--gsd must be > 0");
  options.shore_radial_gsd_m = args.Num("shore-gsd", options.shore_radial_gsd_m);
  if (!(options.shore_radial_gsd_m >= 0.0)) throw tools::UsageError("--shore-gsd must be >= 0");
  options.max_epochs = static_cast<int>(args.Int("epochs", -1));
  options.keyframe_captures = static_cast<int>(args.Int("keyframes", options.keyframe_captures));
  if (options.keyframe_captures < 1 || options.keyframe_captures > 16) {
    throw tools::UsageError("--keyframes must be in 1..16");
  }
  options.bev_cell_m = args.Num("cell", options.bev_cell_m);
  if (!(options.bev_cell_m > 0.0)) throw tools::UsageError("--cell must be > 0");
  options.verbose = !args.Flag("quiet");
  options.diagnostics_prefix = args.Str("diagnostics", "");
  options.roll_selfcal = !args.Flag("no-roll-selfcal");
  options.open_water_references = !args.Flag("no-appearance-references");
  options.pipeline.keyframe_shoreline_fit = !args.Flag("no-shoreline-fit");
  options.pipeline.frame_shoreline_fit = options.pipeline.keyframe_shoreline_fit;
  options.dump_frames = args.Flag("dump-frames");
  options.oracle_poses = args.Flag("oracle-poses");
  options.oracle_calibration = args.Flag("oracle-calibration");
  if (options.dump_frames && options.diagnostics_prefix.empty()) {
    throw tools::UsageError("--dump-frames needs --diagnostics PREFIX");
  }
  return options;
}

const std::set<std::string> kAccuracyOptions = {"help",
                                                "scenario",
                                                "method",
                                                "seed",
                                                "seeds",
                                                "sites",
                                                "first-seed",
                                                "json",
                                                "gsd",
                                                "epochs",
                                                "keyframes",
                                                "cell",
                                                "quiet",
                                                "diagnostics",
                                                "no-roll-selfcal",
                                                "no-shoreline-fit",
                                                "no-appearance-references",
                                                "dump-frames",
                                                "jobs",
                                                "oracle-poses",
                                                "oracle-calibration",
                                                "shore-gsd"};

// --sites N --first-seed S: generated sites (bench/accuracy_sites.h).
int RunSitesCmd(const tools::Args& args) {
  for (const char* other : {"scenario", "seeds", "diagnostics", "dump-frames"}) {
    if (args.Has(other)) {
      throw tools::UsageError(std::string("--sites and --") + other +
                              ": --sites generates its own scenarios, one run each (use "
                              "--scenario for one site's --seeds or --diagnostics)");
    }
  }
  bench::SitesOptions options;
  const long sites = args.Int("sites", 0);
  if (sites < 1 || sites > 1000) {
    throw tools::UsageError("--sites must be in 1..1000, got " + args.Str("sites"));
  }
  options.sites = static_cast<int>(sites);
  if (!args.Has("first-seed")) throw tools::UsageError("--sites needs --first-seed S");
  const long first = args.Int("first-seed", 0);
  if (first < 0 || first > 4294967295L - (sites - 1)) {
    throw tools::UsageError("--first-seed must be in 0..4294967295 - (sites - 1), got " +
                            args.Str("first-seed"));
  }
  options.first_seed = static_cast<unsigned>(first);
  const long jobs = args.Int("jobs", 1);
  if (jobs < 1 || jobs > 64) {
    throw tools::UsageError("--jobs must be in 1..64, got " + std::to_string(jobs));
  }
  options.jobs = static_cast<int>(jobs);
  options.accuracy = AccuracyOptionsFromArgs(args);
  const bool progress = options.accuracy.verbose;
  options.accuracy.verbose = false;  // per-site diagnostics: --scenario with one site
  options.Check();
  const auto json_path = args.OptStr("json");
  if (json_path) WriteJson(*json_path, bench::SitesJson({}, options));  // fails early
  cv::setNumThreads(1);
  if (progress) {
    std::fprintf(stderr, "[bench] sites %u..%u, simulation seed %u, %d at once\n",
                 options.first_seed, options.first_seed + options.sites - 1,
                 options.accuracy.seed, options.jobs);
  }
  // Each finished site is printed at once and the JSON rewritten with the sites so far, so
  // an interrupted run keeps what it measured.
  std::vector<bench::SiteResult> done;
  const std::vector<bench::SiteResult> results =
      bench::RunSites(options, {}, [&](const bench::SiteResult& r) {
        std::fputs(bench::SiteTable(r, options).c_str(), stdout);
        std::fflush(stdout);
        done.push_back(r);
        if (json_path) WriteJson(*json_path, bench::SitesJson(done, options));
      });
  std::fputs(bench::SitesSummaryTable(results, options).c_str(), stdout);
  if (json_path) WriteJson(*json_path, bench::SitesJson(results, options));
  return 0;
}

int RunAccuracyCmd(const tools::Args& args) {
  args.RejectUnknown(kAccuracyOptions);
  if (args.Has("sites")) return RunSitesCmd(args);
  if (args.Has("first-seed")) throw tools::UsageError("--first-seed needs --sites N");
  bench::AccuracyOptions options = AccuracyOptionsFromArgs(args);
  const std::vector<unsigned> seeds = ParseSeeds(args);
  if (!seeds.empty() && !options.diagnostics_prefix.empty()) {
    throw tools::UsageError("--diagnostics takes one run: use --seed, not --seeds");
  }
  const long jobs = args.Int("jobs", 1);
  if (jobs < 1 || jobs > 64) {
    throw tools::UsageError("--jobs must be in 1..64, got " + std::to_string(jobs));
  }
  if (jobs > 1 && seeds.empty()) throw tools::UsageError("--jobs needs --seeds");
  if (jobs > 1 && options.verbose) {
    throw tools::UsageError(
        "--jobs > 1 needs --quiet (parallel runs' diagnostics would interleave)");
  }
  const sim::Scenario scenario = LoadScenarioArg(args);
  cv::setNumThreads(1);
  if (seeds.empty()) {
    const bench::AccuracyReport report = bench::RunAccuracy(scenario, options);
    std::fputs(bench::AccuracyTable(report).c_str(), stdout);
    if (auto path = args.OptStr("json")) WriteJson(*path, bench::AccuracyJson(report));
    return 0;
  }
  std::vector<bench::SeededReport> runs(seeds.size());
  if (jobs == 1) {
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      options.seed = seeds[i];
      runs[i] = {seeds[i], bench::RunAccuracy(scenario, options)};
      std::printf("seed %u\n%s\n", seeds[i], bench::AccuracyTable(runs[i].report).c_str());
      std::fflush(stdout);
    }
  } else {
    // Each run is independent (its own renderer, cameras and pipeline scratch per thread).
    std::atomic<std::size_t> next{0};
    std::vector<std::string> errors(seeds.size());
    auto worker = [&] {
      for (std::size_t i = next++; i < seeds.size(); i = next++) {
        bench::AccuracyOptions mine = options;
        mine.seed = seeds[i];
        try {
          runs[i] = {seeds[i], bench::RunAccuracy(scenario, mine)};
        } catch (const std::exception& e) {
          errors[i] = e.what();
        }
      }
    };
    std::vector<std::thread> pool;
    for (long j = 0; j < std::min<long>(jobs, static_cast<long>(seeds.size())); ++j) {
      pool.emplace_back(worker);
    }
    for (std::thread& t : pool) t.join();
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      if (!errors[i].empty()) {
        throw std::runtime_error("seed " + std::to_string(seeds[i]) + ": " + errors[i]);
      }
      std::printf("seed %u\n%s\n", seeds[i], bench::AccuracyTable(runs[i].report).c_str());
    }
  }
  std::fputs(bench::SeedsTable(runs).c_str(), stdout);
  if (auto path = args.OptStr("json")) WriteJson(*path, bench::SeedsJson(runs));
  return 0;
}

int RunSpeedCmd(const tools::Args& args) {
  args.RejectUnknown({"help", "scenario", "repeats", "json"});
  bench::SpeedOptions options;
  options.repeats = static_cast<int>(args.Int("repeats", options.repeats));
  if (options.repeats < 1) throw tools::UsageError("--repeats must be >= 1");
  sim::Scenario scenario;
  if (args.Has("scenario")) {
    scenario = LoadScenarioArg(args);
  } else {
    const std::string fallback = std::string(ICEWATCH_DEFAULT_SCENARIO);
    try {
      scenario = sim::LoadScenario(fallback);
    } catch (const sim::ScenarioError& e) {
      throw tools::UsageError(std::string("--scenario not given and the default failed: ") +
                              e.what());
    }
  }
  cv::setNumThreads(1);
  const bench::SpeedReport report = bench::RunSpeed(scenario, options);
  std::fputs(bench::SpeedTable(report).c_str(), stdout);
  if (auto path = args.OptStr("json")) WriteJson(*path, bench::SpeedJson(report));
  return 0;
}

int RunRealImagesCmd(const tools::Args& args) {
  args.RejectUnknown({"help", "manifest", "json", "overlays", "overlay-width", "model"});
  std::vector<bench::RealFrame> frames;
  try {
    frames = bench::LoadRealImageManifest(args.Str("manifest"));
  } catch (const bench::ManifestError& e) {
    throw tools::UsageError(std::string("--manifest: ") + e.what());
  }
  const long width = args.Int("overlay-width", 960);
  if (width < 0) throw tools::UsageError("--overlay-width must be >= 0");
  const auto overlays = args.OptStr("overlays");
  if (overlays) std::filesystem::create_directories(*overlays);
  std::optional<cv::dnn::Net> net;
  if (auto model = args.OptStr("model")) {
    try {
      net = measure::LoadSegModel(*model);
    } catch (const std::runtime_error& e) {
      throw tools::UsageError(std::string("--model: ") + e.what());
    }
  }
  cv::setNumThreads(1);
  const bench::RealImagesReport report =
      bench::RunRealImages(frames, [&net](const cv::Mat& frame, const cv::Mat1b& roi) {
        return net ? measure::RunSegModel(*net, frame, roi) : measure::SegmentIce(frame, roi);
      });
  std::fputs(bench::RealImagesTable(report).c_str(), stdout);
  if (overlays) {
    for (const bench::RealFrameResult& r : report.frames) {
      const std::string out = *overlays + "/" + r.name + "-overlay.jpg";
      if (!cv::imwrite(out, bench::RealFrameOverlay(r, static_cast<int>(width)),
                       {cv::IMWRITE_JPEG_QUALITY, 85})) {
        throw std::runtime_error("--overlays: cannot write " + out);
      }
    }
  }
  if (auto path = args.OptStr("json")) WriteJson(*path, bench::RealImagesJson(report));
  return 0;
}

}  // namespace

int RunBench(const Argv& argv) {
  if (argv.empty() || argv[0] == "--help" || argv[0] == "help") {
    std::fputs(kUsage, argv.empty() ? stderr : stdout);
    return argv.empty() ? 2 : 0;
  }
  const std::string& sub = argv[0];
  if (sub == "daemon") return RunBenchDaemon(Argv(argv.begin() + 1, argv.end()));  // issue 20
  const tools::Args args(Argv(argv.begin() + 1, argv.end()),
                         {"help", "quiet", "no-roll-selfcal", "no-shoreline-fit", "dump-frames",
                          "oracle-poses", "oracle-calibration", "no-appearance-references"});
  if (args.HelpRequested()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (sub == "accuracy") return RunAccuracyCmd(args);
  if (sub == "speed") return RunSpeedCmd(args);
  if (sub == "real-images") return RunRealImagesCmd(args);
  throw tools::UsageError("bench: unknown benchmark '" + sub +
                          "' (accuracy, speed or real-images)");
}

}  // namespace icewatch::cli
