// CameraBackend over the simulator: sim::PtzMechanics + sim::Renderer.
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "sim/ptz_mechanics.h"
#include "sim/renderer.h"
#include "tools/camsim/camera_backend.h"

namespace icewatch::camsim {
namespace {

sim::PtzPose ToSim(const PtzPose& p) { return {p.pan_deg, p.tilt_deg, p.zoom}; }

PtzPose FromSim(const sim::PtzPose& p) { return {p.pan_deg, p.tilt_deg, p.zoom}; }

// The same camera at half the resolution (twice the pixel pitch, same field of view): the
// frames of a travelling head are rendered at a quarter of the cost and scaled up, which
// blurs them as the motion would.
sim::ScenarioCamera HalfResolution(sim::ScenarioCamera camera) {
  camera.sensor.width /= 2;
  camera.sensor.height /= 2;
  camera.sensor.pixel_um *= 2.0;
  camera.truth.principal_offset_px *= 0.5;
  return camera;
}

class ScenarioBackend : public CameraBackend {
 public:
  ScenarioBackend(const sim::ScenarioCamera& camera, std::shared_ptr<const sim::Renderer> renderer,
                  Clock::time_point start, double min_render_interval_s)
      : camera_(camera),
        half_(HalfResolution(camera)),
        renderer_(std::move(renderer)),
        mechanics_(camera, camera.seed, sim::PtzMechanics::Options{}, start),
        min_render_interval_s_(min_render_interval_s) {
    limits_.tilt_min_deg = camera.ptz.tilt_min_deg;
    limits_.tilt_max_deg = camera.ptz.tilt_max_deg;
  }

  const std::string& id() const override { return camera_.id; }
  PtzLimits limits() const override { return limits_; }

  PtzState StateAt(Clock::time_point t) override {
    const sim::PtzState s = mechanics_.StateAt(t);
    return {FromSim(s.reported), s.moving};
  }
  void MoveTo(const PtzPose& target, double speed, Clock::time_point t) override {
    mechanics_.Command(ToSim(ClampToLimits(target, limits_)), t, speed);
  }
  void Stop(Clock::time_point t) override { mechanics_.Stop(t); }
  void Reset(Clock::time_point t) override { mechanics_.Reset(t); }
  void SetNeverReach(bool on) override { mechanics_.SetNeverReachesTarget(on); }
  cv::Size frame_size() const override { return {camera_.sensor.width, camera_.sensor.height}; }

  cv::Mat Frame(Clock::time_point t) override {
    const sim::PtzState s = mechanics_.StateAt(t);
    const sim::TruePointing pointing = sim::TruePointingFor(camera_, s.true_pose);
    const auto wall = std::chrono::steady_clock::now();
    std::lock_guard lock(frame_mutex_);
    const int epoch = EpochIndex(t);
    const bool same_view =
        !last_.empty() && epoch == last_epoch_ &&
        std::abs(pointing.azimuth_deg - last_pointing_.azimuth_deg) < 0.002 &&
        std::abs(pointing.depression_deg - last_pointing_.depression_deg) < 0.002 &&
        std::abs(pointing.zoom - last_pointing_.zoom) < 1e-4;
    // While the head travels every frame is a new render (at half resolution): a repeated
    // frame of the move would look like a still view to a client waiting for one. The first
    // frame after the move is a full render at once; after that only the wind's jitter moves
    // the view, rendered at most every min_render_interval_s.
    const double since_s = std::chrono::duration<double>(wall - last_wall_).count();
    const bool rate_limited = !s.in_motion && !last_in_motion_ && since_s < min_render_interval_s_;
    if (!last_.empty() && (same_view || rate_limited)) return last_;
    sim::RenderOptions options = renderer_->options();
    options.jpeg = false;  // the snapshot and RTSP paths compress themselves
    options.truth_mask = false;
    options.noise_seed = camera_.seed;
    if (s.in_motion) {
      cv::Mat up;  // a new buffer: clients may still hold the previous frame
      cv::resize(renderer_->Render(half_, pointing, t, options).image, up, frame_size(), 0, 0,
                 cv::INTER_LINEAR);
      last_ = up;
    } else {
      last_ = renderer_->Render(camera_, pointing, t, options).image;
    }
    last_in_motion_ = s.in_motion;
    last_pointing_ = pointing;
    last_epoch_ = epoch;
    last_wall_ = wall;
    return last_;
  }

 private:
  int EpochIndex(Clock::time_point t) const {
    const sim::IceEpoch* e = renderer_->scenario().IceAt(t);
    return e ? static_cast<int>(e - renderer_->scenario().ice.data()) : -1;
  }

  sim::ScenarioCamera camera_;
  sim::ScenarioCamera half_;  // camera_ at half resolution, for the frames of a move
  std::shared_ptr<const sim::Renderer> renderer_;
  sim::PtzMechanics mechanics_;
  double min_render_interval_s_;
  PtzLimits limits_;
  std::mutex frame_mutex_;
  cv::Mat last_;
  sim::TruePointing last_pointing_;
  bool last_in_motion_ = false;
  int last_epoch_ = -2;
  std::chrono::steady_clock::time_point last_wall_;
};

}  // namespace

std::unique_ptr<CameraBackend> MakeScenarioBackend(const sim::ScenarioCamera& camera,
                                                   std::shared_ptr<const sim::Renderer> renderer,
                                                   Clock::time_point start,
                                                   double min_render_interval_s) {
  return std::make_unique<ScenarioBackend>(camera, std::move(renderer), start,
                                           min_render_interval_s);
}

}  // namespace icewatch::camsim
