// CPU time of the measurement hot paths on a realistic setup: both cameras of a scenario aimed
// (with their true installation) at the floe edge nearest the baseline, rendered noise-free by
// the sim renderer; masks from the truth. Prints thread CPU ms per call (median of N) for
// TriangulateEdge (512 edge points of camera A) and BuildIceMap (2 views), plus the results
// (stereo points, mean point, areas) so that before/after runs can be compared for numerics.
// usage: measure_speed [scenario.json] [N]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "bench/thread_cpu.h"
#include "measure/edge_triangulation.h"
#include "measure/georef.h"
#include "measure/ice_map.h"
#include "measure/ptz_pose.h"
#include "measure/sim_camera_testing.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace {

using namespace icewatch;  // NOLINT(google-build-using-namespace): a small benchmark driver

using icewatch::bench::ThreadCpuMs;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Shot {
  measure::CameraView view;
  cv::Mat1b mask;  // 0 other, 1 water, 2 ice
};

Shot Render(const sim::Scenario& s, const sim::Renderer& renderer, const sim::ScenarioCamera& c,
            const Eigen::Vector2d& target, double gsd_m, sim::Clock::time_point t) {
  const measure::MountOffsets mount = measure::testing::TrueMount(c);
  const measure::LensCalibration calib = measure::testing::TrueLensCalibration(c);
  const measure::LensDatasheet lens = measure::testing::LensOf(c);
  const measure::AimResult aim = measure::AimAtGroundPoint(
      c.enu, mount, lens, calib, {target.x(), target.y(), s.surface_up_m}, gsd_m);
  Shot shot;
  shot.view.center_in_enu = c.enu;
  shot.view.angles = measure::ViewAnglesFromPtz(mount, aim.pan_deg, aim.tilt_deg);
  shot.view.intrinsics = measure::IntrinsicsAtZoom(lens, calib, aim.zoom);
  sim::TruePointing p;
  p.azimuth_deg = measure::RadToDeg(shot.view.angles.azimuth_rad);
  p.depression_deg = measure::RadToDeg(shot.view.angles.depression_rad);
  p.roll_deg = c.truth.roll_deg;
  p.zoom = aim.zoom;
  sim::RenderOptions opt;
  opt.noise = false;
  opt.jpeg = false;
  const sim::RenderedFrame f = renderer.Render(c, p, t, opt);
  shot.mask = cv::Mat1b(f.truth_mask.size(), static_cast<unsigned char>(0));
  shot.mask.setTo(1, f.truth_mask == sim::kMaskWater);
  shot.mask.setTo(2, f.truth_mask == sim::kMaskIce);
  return shot;
}

// Up to max_points ice/water transitions of a mask, spread evenly over its columns.
std::vector<measure::EdgePolyline> ColumnEdges(const cv::Mat1b& mask, size_t max_points) {
  std::vector<cv::Point2d> all;
  for (int c = 0; c < mask.cols; ++c) {
    for (int r = 0; r + 1 < mask.rows; ++r) {
      const int a = mask(r, c), b = mask(r + 1, c);
      if ((a == 1 && b == 2) || (a == 2 && b == 1)) all.emplace_back(c, r + 0.5);
    }
  }
  measure::EdgePolyline line;
  const size_t n = std::min(all.size(), max_points);
  for (size_t i = 0; i < n; ++i) line.points.push_back(all[i * all.size() / n]);
  line.confidence.assign(line.points.size(), 1.0);
  return {line};
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path =
      argc > 1 ? argv[1] : std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json";
  const int n = argc > 2 ? std::max(1, std::atoi(argv[2])) : 9;
  cv::setNumThreads(1);
  const sim::Scenario s = sim::LoadScenario(path);
  if (s.cameras.size() < 2 || s.ice.empty()) {
    std::fprintf(stderr, "%s: needs two cameras and ice[]\n", path.c_str());
    return 2;
  }
  const sim::Renderer renderer(s);
  // The epoch with one large floe, else the first.
  const sim::IceEpoch* epoch = &s.ice.front();
  for (const auto& e : s.ice) {
    if (e.polygons.size() == 1 && e.truth_area_m2 > 10000) {
      epoch = &e;
      break;
    }
  }
  const auto t = epoch->from + std::chrono::hours(1);
  const Eigen::Vector2d mid = 0.5 * (s.cameras[0].enu.head<2>() + s.cameras[1].enu.head<2>());
  Eigen::Vector2d target = epoch->polygons[0][0][0];
  for (const auto& v : epoch->polygons[0][0]) {
    if ((v - mid).norm() < (target - mid).norm()) target = v;
  }
  std::printf("scenario %s, epoch %s, %d runs, thread CPU ms (median)\n", s.name.c_str(),
              epoch->from_iso.c_str(), n);

  measure::Ring2 shore(s.reservoir.begin(), s.reservoir.end());
  for (const double gsd : {0.05, 0.12}) {
    const Shot a = Render(s, renderer, s.cameras[0], target, gsd, t);
    const Shot b = Render(s, renderer, s.cameras[1], target, gsd, t);
    const auto edges = ColumnEdges(a.mask, 512);
    measure::ViewErrorModel err;
    std::vector<double> tri_ms, map_ms;
    measure::TriangulatedEdge e;
    measure::IceMap map;
    for (int i = 0; i < n; ++i) {
      double c0 = ThreadCpuMs();
      e = measure::TriangulateEdge(edges, a.view, err, b.view, err, b.mask, s.surface_up_m);
      tri_ms.push_back(ThreadCpuMs() - c0);
      std::vector<measure::IceObservation> obs(2);
      obs[0].view = a.view;
      obs[0].mask = a.mask;
      obs[0].error = err;
      obs[1].view = b.view;
      obs[1].mask = b.mask;
      obs[1].error = err;
      c0 = ThreadCpuMs();
      map = measure::BuildIceMap(shore, s.surface_up_m, obs, {e});
      map_ms.push_back(ThreadCpuMs() - c0);
    }
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    int count = 0;
    for (const auto& line : e.polylines) {
      for (const auto& p : line) {
        mean += p.point_en;
        ++count;
      }
    }
    if (count > 0) mean /= count;
    std::printf(
        "gsd %.2f m: TriangulateEdge %zu pts: %.2f ms  (stereo %d mono %d dropped %d, mean "
        "(%.4f, %.4f), corr %.6f deg)\n",
        gsd, edges.empty() ? size_t{0} : edges[0].points.size(), Median(tri_ms), e.stereo_points,
        e.mono_points, e.dropped_points, mean.x(), mean.y(),
        measure::RadToDeg(e.depression_correction_a_rad));
    std::printf(
        "gsd %.2f m: BuildIceMap 2 views %dx%d: %.2f ms  (ice %.3f m2, observed %.3f m2, sigma "
        "%.4f m2, %zu polygons)\n",
        gsd, map.raster.cols, map.raster.rows, Median(map_ms), map.ice_area_m2,
        map.observed_area_m2, map.area_sigma_m2, map.ice_polygons.size());
  }
  return 0;
}
