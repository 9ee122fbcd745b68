// Render speed of the scene renderer: ms per 1920x1080 frame, median of N, one thread.
// usage: render_speed [scenario.json] [N]   (default: the shared reservoir-a scenario, N = 15)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/renderer.h"
#include "sim/scenario.h"

namespace {

using icewatch::sim::Clock;

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Timing {
  double wall_ms;
  double cpu_ms;
};

Timing MedianMs(const icewatch::sim::Renderer& renderer, const icewatch::sim::ScenarioCamera& cam,
                const icewatch::sim::RenderOptions& options, Clock::time_point t, int n,
                bool reuse) {
  std::vector<double> ms, cpu;
  icewatch::sim::RenderedFrame frame;
  for (int i = 0; i < n; ++i) {
    // Vary the pose: pan across the reservoir, two zoom levels.
    icewatch::sim::PtzPose pose{10.0 + 7.0 * (i % 8), 4.0 + 0.5 * (i % 3), (i % 2) ? 0.0 : 0.3};
    const auto pointing = icewatch::sim::TruePointingFor(cam, pose);
    const double c0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    if (reuse) {
      renderer.RenderInto(cam, pointing, t + std::chrono::milliseconds(200 * i), options, &frame);
    } else {
      frame = renderer.Render(cam, pointing, t + std::chrono::milliseconds(200 * i), options);
    }
    const auto t1 = std::chrono::steady_clock::now();
    cpu.push_back(ThreadCpuMs() - c0);
    if (frame.image.empty()) std::fprintf(stderr, "empty frame\n");
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu.begin(), cpu.end());
  return {ms[ms.size() / 2], cpu[cpu.size() / 2]};
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path =
      argc > 1 ? argv[1] : std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";
  const int n = argc > 2 ? std::max(1, std::atoi(argv[2])) : 15;
  cv::setNumThreads(1);
  const auto scenario = icewatch::sim::LoadScenario(path);
  const auto& cam = scenario.cameras.front();
  const auto t = icewatch::sim::ParseIsoTime("2026-12-21T10:00:00Z");

  const auto b0 = std::chrono::steady_clock::now();
  const icewatch::sim::Renderer renderer(scenario);
  renderer.Render(cam, icewatch::sim::TruePointingFor(cam, {}), t);  // builds the epoch raster
  const double setup_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - b0).count();

  icewatch::sim::RenderOptions plain;
  plain.noise = false;
  plain.jpeg = false;
  icewatch::sim::RenderOptions noisy = plain;
  noisy.noise = true;
  icewatch::sim::RenderOptions full = noisy;
  full.jpeg = true;
  icewatch::sim::RenderOptions no_mask = plain;
  no_mask.truth_mask = false;

  std::printf("render_speed: %s, camera %s, %dx%d, median of %d, 1 thread\n", scenario.name.c_str(),
              cam.id.c_str(), cam.sensor.width, cam.sensor.height, n);
  std::printf("  setup (static scene + first epoch raster + 1 frame): %.1f ms\n", setup_ms);
  // Thread CPU time too: on a shared machine the wall time includes waiting for a core.
  const auto print = [&](const char* what, const icewatch::sim::RenderOptions& options,
                         bool reuse = false) {
    const Timing tm = MedianMs(renderer, cam, options, t, n, reuse);
    std::printf("  %-40s %6.1f ms/frame wall, %6.1f ms/frame thread CPU\n", what, tm.wall_ms,
                tm.cpu_ms);
  };
  print("render, no noise, no jpeg, truth mask:", plain);
  print("render, no noise, no jpeg, no mask:", no_mask);
  print("render + sensor noise:", noisy);
  print("render + noise + jpeg encode/decode:", full);
  print("as the first line, buffers reused (RenderInto):", plain, true);
  print("render + noise, buffers reused:", noisy, true);
  return 0;
}
