#include "sim/renderer.h"

#include <cmath>
#include <stdexcept>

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

namespace icewatch::sim {
struct Renderer::Impl {};
Renderer::Renderer(const Scenario& scenario, RenderOptions options)
    : scenario_(scenario), options_(options), impl_(std::make_unique<Impl>()) {
  options_.Check();
}
Renderer::~Renderer() = default;
RenderedFrame Renderer::Render(const ScenarioCamera& camera, const TruePointing& pointing,
                               Clock::time_point t) const {
  return Render(camera, pointing, t, options_);
}
RenderedFrame Renderer::Render(const ScenarioCamera& camera, const TruePointing& pointing,
                               Clock::time_point t, const RenderOptions& options) const {
  RenderedFrame f;
  f.image = cv::Mat(camera.sensor.height, camera.sensor.width, CV_8UC3, cv::Scalar(128, 128, 128));
  if (options.truth_mask) f.truth_mask = cv::Mat(f.image.size(), CV_8U, cv::Scalar(kMaskLand));
  f.pointing = pointing;
  f.time = t;
  return f;
}
RenderedFrame RenderFrame(const Scenario& scenario, const ScenarioCamera& camera,
                          const TruePointing& pointing, Clock::time_point t,
                          const RenderOptions& options) {
  Renderer r(scenario, options);
  return r.Render(camera, pointing, t);
}
}  // namespace icewatch::sim
