#include "bench/seg_frames.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "sim/appearance_random.h"

namespace icewatch::bench {

namespace {

const char* SurfaceName(sim::IceSurface s) {
  switch (s) {
    case sim::IceSurface::kClear:
      return "clear";
    case sim::IceSurface::kGrey:
      return "grey";
    case sim::IceSurface::kSnow:
      return "snow";
  }
  return "?";
}

// A uniformly random point inside the reservoir ring (rejection sampling in its bounding box).
Eigen::Vector2d RandomReservoirPoint(const sim::Scenario& s, std::mt19937& rng) {
  std::vector<cv::Point2f> ring;
  cv::Point2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
  for (const auto& p : s.reservoir) {
    ring.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    lo.x = std::min(lo.x, ring.back().x);
    lo.y = std::min(lo.y, ring.back().y);
    hi.x = std::max(hi.x, ring.back().x);
    hi.y = std::max(hi.y, ring.back().y);
  }
  std::uniform_real_distribution<float> ux(lo.x, hi.x), uy(lo.y, hi.y);
  for (int i = 0; i < 1000; ++i) {
    const cv::Point2f q(ux(rng), uy(rng));
    if (cv::pointPolygonTest(ring, q, false) > 0) return {q.x, q.y};
  }
  return {0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y)};
}

}  // namespace

std::string SegFrameClass(const sim::IceEpoch& e) {
  const std::string a = sim::AppearanceClass(e.appearance, e.surface);
  if (!e.polygons.empty()) return a;
  // No ice on the water: the class is the water's part of the appearance class.
  const size_t w = a.find("water ");
  return "open water" + (w == std::string::npos ? std::string() : ", " + a.substr(w));
}

int ForEachSegFrame(const std::string& scenario_path, const SegFrameOptions& options,
                    const std::function<void(const SegFrame&)>& visit) {
  // The renderer reads each epoch's surface and appearance from the scenario at render time
  // (only the ice geometry is cached), so this copy is edited before every frame.
  sim::Scenario scenario = sim::LoadScenario(scenario_path);
  sim::RenderOptions ro;
  ro.noise_seed = options.seed;
  const sim::Renderer renderer(scenario, ro);
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::string stem = std::filesystem::path(scenario_path).stem().string();
  int kept = 0, skipped = 0;
  sim::RenderedFrame f;
  // Epoch by epoch: the renderer keeps the rasters of only two epochs.
  for (size_t ei = 0; ei < scenario.ice.size(); ++ei) {
    sim::IceEpoch& epoch = scenario.ice[ei];
    const sim::IceSurface scenario_surface = epoch.surface;
    for (int k = 0; k < options.frames_per_epoch; ++k) {
      epoch.surface = scenario_surface;
      if (!epoch.polygons.empty() && u(rng) < options.surface_swap) {
        epoch.surface = static_cast<sim::IceSurface>(static_cast<int>(3.0 * u(rng)) % 3);
      }
      epoch.appearance = sim::RandomAppearance(static_cast<unsigned>(rng()), epoch.surface,
                                               !epoch.polygons.empty());
      const auto& cam =
          scenario.cameras[static_cast<size_t>(u(rng) * 1e6) % scenario.cameras.size()];
      const Eigen::Vector2d aim = RandomReservoirPoint(scenario, rng);
      const Eigen::Vector2d d = aim - cam.enu.head<2>();
      sim::TruePointing p;
      p.azimuth_deg = std::atan2(d.x(), d.y()) * 180.0 / M_PI + 6.0 * (u(rng) - 0.5);
      p.depression_deg = std::atan2(cam.enu.z() - scenario.surface_up_m, d.norm()) * 180.0 / M_PI +
                         3.0 * (u(rng) - 0.5);
      p.roll_deg = 2.0 * (u(rng) - 0.5);
      p.zoom = options.max_zoom * u(rng);
      const auto t = epoch.from + std::chrono::minutes(static_cast<int>(8 * 60 + 480 * u(rng)));
      renderer.RenderInto(cam, p, t, ro, &f);
      const cv::Mat1b truth = f.truth_mask;
      const long ice = cv::countNonZero(truth == sim::kMaskIce);
      const long water = cv::countNonZero(truth == sim::kMaskWater);
      if (ice + water < options.min_roi_share * static_cast<double>(truth.total())) {
        ++skipped;
        continue;
      }
      const auto& a = epoch.appearance;
      SegFrame sf;
      sf.frame = &f;
      sf.epoch = &epoch;
      sf.camera = cam.id;
      sf.scenario = stem;
      sf.index = kept++;
      sf.meta = {
          {"scenario", stem},
          {"epoch", ei},
          {"ice_polygons", epoch.polygons.size()},
          {"surface", SurfaceName(epoch.surface)},
          {"class", SegFrameClass(epoch)},
          {"camera", cam.id},
          {"azimuth_deg", p.azimuth_deg},
          {"depression_deg", p.depression_deg},
          {"zoom", p.zoom},
          {"truth_ice_fraction", static_cast<double>(ice) / static_cast<double>(ice + water)},
          {"appearance",
           {{"sun_azimuth_deg", a.sun_azimuth_deg},
            {"sun_elevation_deg", a.sun_elevation_deg},
            {"fog_visibility_m", a.fog_visibility_m},
            {"noise_sigma", a.noise_sigma},
            {"jpeg_quality", a.jpeg_quality},
            {"glare", a.glare},
            {"overcast", a.sky == sim::SkyKind::kOvercast},
            {"light", a.light},
            {"water_bgr", {a.water_bgr.x(), a.water_bgr.y(), a.water_bgr.z()}},
            {"reflection", a.reflection},
            {"ripple", a.ripple},
            {"wet", a.wet},
            {"treeline_m", a.treeline_m},
            {"land_snow", a.land_snow}}}};
      visit(sf);
    }
    epoch.surface = scenario_surface;
  }
  return skipped;
}

}  // namespace icewatch::bench
