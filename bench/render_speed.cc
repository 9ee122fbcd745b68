// Render speed of the scene renderer: ms per 1920x1080 frame, median of N, one thread.
// usage: render_speed [scenario.json] [N]             speed figures (default: the shared
//                                                     reservoir-a scenario, N = 15)
//        render_speed scenario.json --profile N       only N frames (noise + mask), for profilers
//        render_speed scenario.json --dump DIR        writes a fixed set of frames (PNG) to DIR
//        render_speed scenario.json --compare DIR     renders the same set and compares it with
//                                                     DIR: image max/mean abs diff, mask mismatches
// The dump/compare pair checks that a speed change leaves the picture as it was.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bench/thread_cpu.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace {

using icewatch::sim::Clock;
namespace sim = icewatch::sim;

using icewatch::bench::ThreadCpuMs;

struct Timing {
  double wall_ms;
  double cpu_ms;
  double min_cpu_ms;  // least disturbed by other processes on a shared machine
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Each of n poses is rendered kRepeats times: `cpu_ms` is the median over all renders,
// `min_cpu_ms` the median over poses of each pose's fastest repeat (the least disturbed by other
// processes on a shared machine; the figure to compare before/after).
constexpr int kRepeats = 3;

Timing MedianMs(const sim::Renderer& renderer, const sim::ScenarioCamera& cam,
                const sim::RenderOptions& options, Clock::time_point t, int n, bool reuse,
                int repeats = kRepeats) {
  std::vector<double> ms, cpu, best;
  sim::RenderedFrame frame;
  for (int i = 0; i < n; ++i) {
    // Vary the pose: pan across the reservoir, two zoom levels.
    sim::PtzPose pose{10.0 + 7.0 * (i % 8), 4.0 + 0.5 * (i % 3), (i % 2) ? 0.0 : 0.3};
    const auto pointing = sim::TruePointingFor(cam, pose);
    double pose_best = 1e300;
    for (int k = 0; k < repeats; ++k) {
      const double c0 = ThreadCpuMs();
      const auto t0 = std::chrono::steady_clock::now();
      const auto when = t + std::chrono::milliseconds(200 * i);
      if (reuse) {
        renderer.RenderInto(cam, pointing, when, options, &frame);
      } else {
        frame = renderer.Render(cam, pointing, when, options);
      }
      const auto t1 = std::chrono::steady_clock::now();
      cpu.push_back(ThreadCpuMs() - c0);
      pose_best = std::min(pose_best, cpu.back());
      if (frame.image.empty()) std::fprintf(stderr, "empty frame\n");
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    best.push_back(pose_best);
  }
  return {Median(ms), Median(cpu), Median(best)};
}

// OpenCV's JPEG encode (and decode) of rendered frames, timed alone.
Timing JpegMs(const sim::Renderer& renderer, const sim::ScenarioCamera& cam, Clock::time_point t,
              int n, int quality, bool decode) {
  sim::RenderOptions o;
  o.jpeg = false;
  o.truth_mask = false;
  std::vector<double> ms, cpu;
  for (int i = 0; i < n * kRepeats; ++i) {
    sim::PtzPose pose{10.0 + 7.0 * (i % 8), 4.0 + 0.5 * (i % 3), (i % 2) ? 0.0 : 0.3};
    sim::RenderedFrame frame = renderer.Render(cam, sim::TruePointingFor(cam, pose), t, o);
    std::vector<std::uint8_t> jpeg;
    const double c0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    cv::imencode(".jpg", frame.image, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality});
    if (decode) cv::imdecode(jpeg, cv::IMREAD_COLOR, &frame.image);
    const auto t1 = std::chrono::steady_clock::now();
    cpu.push_back(ThreadCpuMs() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  return {Median(ms), Median(cpu), Median(cpu)};
}

struct DumpFrame {
  std::string name;
  const sim::ScenarioCamera* cam;
  sim::TruePointing pointing;
  Clock::time_point t;
  sim::RenderOptions options;
};

// A fixed set: both cameras, every ice epoch (and before the first), several pans, tilts (some
// with sky) and zooms, without noise and JPEG; plus a few with noise (deterministic seed).
std::vector<DumpFrame> DumpSet(const sim::Scenario& scenario) {
  std::vector<DumpFrame> set;
  std::vector<Clock::time_point> times{sim::ParseIsoTime("2026-11-01T10:00:00Z")};
  for (const auto& e : scenario.ice) times.push_back(e.from + std::chrono::hours(34));
  const sim::PtzPose poses[] = {{10.0, 4.0, 0.3}, {45.0, 1.0, 0.0}, {80.0, 6.0, 0.6},
                                {-20.0, 3.0, 1.0}, {130.0, -3.0, 0.0}, {200.0, 10.0, 0.2}};
  for (const auto& cam : scenario.cameras) {
    for (std::size_t ti = 0; ti < times.size(); ++ti) {
      for (std::size_t pi = 0; pi < std::size(poses); ++pi) {
        if ((ti + pi) % 2 == 1) continue;  // half the grid keeps the set quick
        DumpFrame f{cam.id + "_t" + std::to_string(ti) + "_p" + std::to_string(pi), &cam,
                    sim::TruePointingFor(cam, poses[pi]), times[ti], {}};
        f.options.noise = false;
        f.options.jpeg = false;
        set.push_back(f);
      }
    }
    DumpFrame noisy{cam.id + "_noise", &cam, sim::TruePointingFor(cam, poses[0]), times[2], {}};
    noisy.options.jpeg = false;
    noisy.options.noise_seed = 7;
    set.push_back(noisy);
  }
  return set;
}

int DumpOrCompare(const sim::Scenario& scenario, const std::string& dir, bool compare) {
  const sim::Renderer renderer(scenario);
  if (!compare) std::filesystem::create_directories(dir);
  double worst_max = 0.0, sum_mean = 0.0;
  long long total_px = 0, total_mask_diff = 0, total_px_diff = 0;
  int frames = 0;
  for (const DumpFrame& f : DumpSet(scenario)) {
    const sim::RenderedFrame r = renderer.Render(*f.cam, f.pointing, f.t, f.options);
    const std::string img_path = dir + "/" + f.name + ".png";
    const std::string mask_path = dir + "/" + f.name + "_mask.png";
    if (!compare) {
      cv::imwrite(img_path, r.image);
      cv::imwrite(mask_path, r.truth_mask);
      continue;
    }
    const cv::Mat ref = cv::imread(img_path, cv::IMREAD_COLOR);
    const cv::Mat ref_mask = cv::imread(mask_path, cv::IMREAD_GRAYSCALE);
    if (ref.empty() || ref_mask.empty() || ref.size() != r.image.size()) {
      std::fprintf(stderr, "render_speed --compare: %s or its mask missing or of another size\n",
                   img_path.c_str());
      return 1;
    }
    cv::Mat diff;
    cv::absdiff(ref, r.image, diff);
    double max_diff = 0.0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
    const double mean_diff = cv::mean(diff.reshape(1))[0];
    const int px_diff = cv::countNonZero(diff.reshape(1) > 0);
    const int mask_diff = cv::countNonZero(ref_mask != r.truth_mask);
    std::printf("  %-22s max %3.0f  mean %.5f  channel values differing %8d  mask pixels %6d\n",
                f.name.c_str(), max_diff, mean_diff, px_diff, mask_diff);
    worst_max = std::max(worst_max, max_diff);
    sum_mean += mean_diff;
    total_px += static_cast<long long>(r.image.total());
    total_mask_diff += mask_diff;
    total_px_diff += px_diff;
    ++frames;
  }
  if (compare) {
    std::printf("compare %d frames: image max abs diff %.0f, mean abs diff %.5f, channel values "
                "differing %.4f %%, mask pixels differing %lld (%.5f %%)\n",
                frames, worst_max, sum_mean / std::max(1, frames),
                100.0 * static_cast<double>(total_px_diff) / (3.0 * static_cast<double>(total_px)),
                total_mask_diff,
                100.0 * static_cast<double>(total_mask_diff) / static_cast<double>(total_px));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path =
      argc > 1 ? argv[1] : std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";
  cv::setNumThreads(1);
  const auto scenario = sim::LoadScenario(path);
  if (argc > 3 && (std::string(argv[2]) == "--dump" || std::string(argv[2]) == "--compare")) {
    return DumpOrCompare(scenario, argv[3], std::string(argv[2]) == "--compare");
  }
  const auto& cam = scenario.cameras.front();
  const auto t = sim::ParseIsoTime("2026-12-21T10:00:00Z");
  if (argc > 3 && std::string(argv[2]) == "--profile") {
    // Only frames as a camera delivers them (noise + mask, no JPEG): for callgrind/perf.
    const sim::Renderer renderer(scenario);
    sim::RenderOptions o;
    o.jpeg = false;
    const Timing tm = MedianMs(renderer, cam, o, t, std::max(1, std::atoi(argv[3])), false, 1);
    std::printf("profile: %.2f ms/frame thread CPU (median)\n", tm.cpu_ms);
    return 0;
  }
  const int n = argc > 2 ? std::max(1, std::atoi(argv[2])) : 15;

  const auto b0 = std::chrono::steady_clock::now();
  const sim::Renderer renderer(scenario);
  renderer.Render(cam, sim::TruePointingFor(cam, {}), t);  // builds the epoch raster
  const double setup_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - b0).count();

  sim::RenderOptions plain;
  plain.noise = false;
  plain.jpeg = false;
  plain.truth_mask = false;
  sim::RenderOptions plain_mask = plain;
  plain_mask.truth_mask = true;
  sim::RenderOptions noisy = plain;
  noisy.noise = true;
  sim::RenderOptions noisy_mask = noisy;
  noisy_mask.truth_mask = true;
  sim::RenderOptions full = noisy;
  full.jpeg = true;

  std::printf("render_speed: %s, camera %s, %dx%d, median of %d, 1 thread\n", scenario.name.c_str(),
              cam.id.c_str(), cam.sensor.width, cam.sensor.height, n);
  std::printf("  setup (static scene + first epoch raster + 1 frame): %.1f ms\n", setup_ms);
  // Thread CPU time is the figure: on a shared machine the wall time includes waiting for a core.
  const auto report = [](const char* what, const Timing& tm) {
    std::printf("  %-50s %6.1f ms thread CPU (best-of-%d %6.1f), %6.1f ms wall\n", what, tm.cpu_ms, kRepeats,
                tm.min_cpu_ms, tm.wall_ms);
  };
  const auto print = [&](const char* what, const sim::RenderOptions& options, bool reuse) {
    report(what, MedianMs(renderer, cam, options, t, n, reuse));
  };
  const Timing bare = MedianMs(renderer, cam, plain, t, n, false);
  report("frame, no noise, no mask:", bare);
  print("frame, no noise + truth mask:", plain_mask, false);
  const Timing with_noise = MedianMs(renderer, cam, noisy, t, n, false);
  report("frame + sensor noise (as a camera delivers it):", with_noise);
  report("  sensor noise alone (difference of medians):",
         {with_noise.wall_ms - bare.wall_ms, with_noise.cpu_ms - bare.cpu_ms,
          with_noise.min_cpu_ms - bare.min_cpu_ms});
  print("frame + sensor noise + truth mask:", noisy_mask, false);
  print("frame + sensor noise, buffers reused (RenderInto):", noisy, true);
  print("frame + noise + mask, buffers reused:", noisy_mask, true);
  const int quality = scenario.appearance.jpeg_quality;
  report("JPEG encode alone (OpenCV imencode):", JpegMs(renderer, cam, t, n, quality, false));
  report("JPEG encode + decode (OpenCV):", JpegMs(renderer, cam, t, n, quality, true));
  print("frame + noise + JPEG encode/decode (RenderOptions):", full, false);
  return 0;
}
