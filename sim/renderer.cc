#include "sim/renderer.h"

#include <algorithm>
#include <cstddef>
#include <cmath>
#include <map>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "sim/render_scene.h"

namespace icewatch::sim {

TruePointing TruePointingFor(const ScenarioCamera& camera, const PtzPose& pose,
                             const PointingError& error) {
  TruePointing p;
  p.azimuth_deg = std::fmod(camera.truth.pan_zero_azimuth_deg + pose.pan_deg + error.pan_deg, 360.0);
  if (p.azimuth_deg < 0.0) p.azimuth_deg += 360.0;
  p.depression_deg = pose.tilt_deg + camera.truth.tilt_offset_deg + error.tilt_deg;
  p.roll_deg = camera.truth.roll_deg;
  p.zoom = pose.zoom;
  return p;
}

TrueIntrinsics TrueIntrinsicsAt(const ScenarioCamera& camera, double zoom) {
  TrueIntrinsics k;
  const double focal_mm = Interpolate(camera.lens.zoom_curve_mm, zoom) * camera.truth.focal_scale;
  k.f_px = focal_mm / (camera.sensor.pixel_um * 1e-3);
  k.cx = (camera.sensor.width - 1) / 2.0 + camera.truth.principal_offset_px.x();
  k.cy = (camera.sensor.height - 1) / 2.0 + camera.truth.principal_offset_px.y();
  k.k1 = camera.lens.k1.empty() ? 0.0 : Interpolate(camera.lens.k1, zoom);
  k.k2 = camera.lens.k2.empty() ? 0.0 : Interpolate(camera.lens.k2, zoom);
  return k;
}

void RenderOptions::Check() const {
  if (!(bev_cell_m > 0.0) || bev_cell_m > 5.0) {
    throw std::invalid_argument("RenderOptions.bev_cell_m: must be in (0, 5] m, got " +
                                std::to_string(bev_cell_m));
  }
}

}  // namespace icewatch::sim


// ---- Renderer ----

namespace icewatch::sim {

struct Renderer::Impl {
  StaticScene scene;
  mutable std::mutex mutex;
  // Scene rasters (shore + ice) by epoch index (-1: before the first); only the two most recently used are kept (memory).
  mutable std::map<int, std::shared_ptr<const cv::Mat>> ice_cache;
  mutable std::vector<int> lru;
  // Skylines by camera position (built on first use by an appearance with trees or reflection).
  mutable std::vector<std::shared_ptr<const Skyline>> skylines;

  std::shared_ptr<const Skyline> SkylineFor(const Scenario& scenario,
                                            const Eigen::Vector3d& enu) const {
    {
      std::lock_guard lock(mutex);
      for (const auto& s : skylines) {
        if (s->camera_enu == enu) return s;
      }
    }
    auto built = std::make_shared<const Skyline>(
        BuildSkyline(scene.grid, scene.shore, scene.boxes, scenario.surface_up_m, enu));
    std::lock_guard lock(mutex);
    for (const auto& s : skylines) {
      if (s->camera_enu == enu) return s;
    }
    skylines.push_back(built);
    return built;
  }

  std::shared_ptr<const cv::Mat> SceneRaster(const Scenario& scenario, int epoch) const {
    {
      std::lock_guard lock(mutex);
      auto it = ice_cache.find(epoch);
      if (it != ice_cache.end()) {
        std::erase(lru, epoch);
        lru.push_back(epoch);
        return it->second;
      }
    }
    // Built outside the lock: two threads may build the same epoch once each, harmlessly.
    const cv::Mat ice = epoch < 0 ? cv::Mat() : BuildIceRaster(scene.grid, scenario.reservoir,
                                                             scenario.ice[epoch].polygons);
    auto raster = std::make_shared<const cv::Mat>(BuildSceneRaster(scene.shore, ice));
    std::lock_guard lock(mutex);
    ice_cache[epoch] = raster;
    std::erase(lru, epoch);
    lru.push_back(epoch);
    while (lru.size() > 2) {
      ice_cache.erase(lru.front());
      lru.erase(lru.begin());
    }
    return raster;
  }
};

Renderer::Renderer(const Scenario& scenario, RenderOptions options)
    : scenario_(scenario), options_(options), impl_(std::make_unique<Impl>()) {
  options_.Check();
  if (scenario.reservoir.size() < 3) {
    throw std::invalid_argument("Renderer: scenario " + scenario.name + " has no reservoir ring");
  }
  impl_->scene = MakeStaticScene(scenario, options_);
}

Renderer::~Renderer() = default;

RenderedFrame Renderer::Render(const ScenarioCamera& camera, const TruePointing& pointing,
                               Clock::time_point t) const {
  return Render(camera, pointing, t, options_);
}

namespace {

std::uint64_t Mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

void AddSensorNoise(const std::vector<float>& gauss, double sigma, std::uint64_t seed,
                    cv::Mat* image) {
  const int n = image->cols * 3;
  const std::size_t span = gauss.size() - static_cast<std::size_t>(n);  // >= 1 (see MakeStaticScene)
  const float s = static_cast<float>(sigma);
  std::vector<float> row_buf(static_cast<std::size_t>(n));
  float* __restrict row = row_buf.data();
  for (int v = 0; v < image->rows; ++v) {
    std::uint8_t* __restrict px = image->ptr<std::uint8_t>(v);
    // A random start per row into a long table: rows are decorrelated at no per-sample RNG
    // cost, and the inner loop is a plain contiguous add.
    const std::uint64_t h = Mix64(seed + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(v + 1));
    const float* __restrict g = gauss.data() + (h % span);
    int i = 0;
#if defined(__SSE2__)
    // One pass, 16 bytes at a time: (int)clamp(px + s g + 0.5, 0, 255) as RoundToBytes does.
    const __m128i zero = _mm_setzero_si128();
    const __m128 scale = _mm_set1_ps(s), half = _mm_set1_ps(0.5f);
    const __m128 lo = _mm_setzero_ps(), hi = _mm_set1_ps(255.0f);
    for (; i + 16 <= n; i += 16) {
      const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(px + i));
      const __m128i w0 = _mm_unpacklo_epi8(bytes, zero);
      const __m128i w1 = _mm_unpackhi_epi8(bytes, zero);
      const __m128i d[4] = {_mm_unpacklo_epi16(w0, zero), _mm_unpackhi_epi16(w0, zero),
                            _mm_unpacklo_epi16(w1, zero), _mm_unpackhi_epi16(w1, zero)};
      __m128i q[4];
      for (int k = 0; k < 4; ++k) {
        const __m128 sum = _mm_add_ps(_mm_cvtepi32_ps(d[k]),
                                      _mm_mul_ps(scale, _mm_loadu_ps(g + i + 4 * static_cast<std::ptrdiff_t>(k))));
        q[k] = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(_mm_add_ps(sum, half), lo), hi));
      }
      _mm_storeu_si128(reinterpret_cast<__m128i*>(px + i),
                       _mm_packus_epi16(_mm_packs_epi32(q[0], q[1]), _mm_packs_epi32(q[2], q[3])));
    }
#endif
    for (int k = i; k < n; ++k) row[k - i] = px[k] + s * g[k];
    RoundToBytes(row, n - i, px + i);
  }
}

}  // namespace

RenderedFrame Renderer::Render(const ScenarioCamera& camera, const TruePointing& pointing,
                               Clock::time_point t, const RenderOptions& options) const {
  RenderedFrame f;
  RenderInto(camera, pointing, t, options, &f);
  return f;
}

void Renderer::RenderInto(const ScenarioCamera& camera, const TruePointing& pointing,
                          Clock::time_point t, const RenderOptions& options,
                          RenderedFrame* frame) const {
  options.Check();
  // Writing into a buffer another Mat shares would change that frame: drop it instead.
  for (cv::Mat* m : {&frame->image, &frame->truth_mask}) {
    if (m->u && m->u->refcount > 1) m->release();
  }
  RenderedFrame& f = *frame;
  f.pointing = pointing;
  f.time = t;
  const IceEpoch* epoch = scenario_.IceAt(t);
  f.ice_epoch = epoch ? static_cast<int>(epoch - scenario_.ice.data()) : -1;
  const std::shared_ptr<const cv::Mat> raster = impl_->SceneRaster(scenario_, f.ice_epoch);

  FrameContext ctx;
  ctx.scenario = &scenario_;
  ctx.scene = &impl_->scene;
  ctx.raster = raster.get();
  ctx.surface = epoch ? epoch->surface : IceSurface::kGrey;
  ctx.appearance = epoch ? epoch->appearance : scenario_.appearance;
  std::shared_ptr<const Skyline> skyline;
  if (ctx.appearance.treeline_m > 0.0 || ctx.appearance.reflection > 0.0) {
    skyline = impl_->SkylineFor(scenario_, camera.enu);
    ctx.skyline = skyline.get();
  }
  const double since_epoch = std::chrono::duration<double>(t.time_since_epoch()).count();
  ctx.time_s = std::fmod(since_epoch, 3600.0);

  const CameraRays rays = MakeCameraRays(camera, pointing);
  f.image.create(camera.sensor.height, camera.sensor.width, CV_8UC3);
  if (options.truth_mask) {
    f.truth_mask.create(f.image.size(), CV_8U);
  } else {
    f.truth_mask.release();
  }
  cv::Mat* mask = options.truth_mask ? &f.truth_mask : nullptr;
  RenderGround(ctx, rays, &f.image, mask);
  RenderObjects(ctx, rays, &f.image, mask);

  if (options.noise && ctx.appearance.noise_sigma > 0.0) {
    const auto ticks = static_cast<std::uint64_t>(t.time_since_epoch().count());
    const std::uint64_t seed = Mix64(options.noise_seed ^ Mix64(ticks) ^ (std::uint64_t{camera.seed} << 40));
    AddSensorNoise(impl_->scene.gauss, ctx.appearance.noise_sigma, seed, &f.image);
  }
  if (options.jpeg) {
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", f.image, jpeg, {cv::IMWRITE_JPEG_QUALITY, ctx.appearance.jpeg_quality});
    cv::imdecode(jpeg, cv::IMREAD_COLOR, &f.image);
  }
}

RenderedFrame RenderFrame(const Scenario& scenario, const ScenarioCamera& camera,
                          const TruePointing& pointing, Clock::time_point t,
                          const RenderOptions& options) {
  const Renderer renderer(scenario, options);
  return renderer.Render(camera, pointing, t);
}

}  // namespace icewatch::sim
