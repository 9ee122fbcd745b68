#include "drivers/sim/sim_camera.h"

#include <cmath>
#include <stdexcept>

namespace icewatch::drivers {
namespace {

constexpr std::size_t kTruthsKept = 4;  // each holds a 2 MB truth mask

sim::PtzMechanics::Options MechanicsOptions(const SimCameraOptions& o) {
  sim::PtzMechanics::Options m;
  m.pointing_error = m.backlash = m.wind = !o.exact_mechanics;
  return m;
}

const sim::ScenarioCamera& FindOrThrow(const sim::Scenario& scenario, const std::string& id) {
  const sim::ScenarioCamera* c = scenario.FindCamera(id);
  if (!c) {
    throw std::invalid_argument("SimCamera: no camera '" + id + "' in scenario " + scenario.name);
  }
  return *c;
}

class SimPtzDriver : public PtzDriver {
 public:
  explicit SimPtzDriver(std::shared_ptr<SimCamera> camera) : camera_(std::move(camera)) {}
  const std::string& camera_id() const override { return camera_->camera_id(); }
  Capabilities capabilities() const override { return camera_->capabilities(); }
  void Connect() override {}
  PtzStatus GetStatus() override { return camera_->GetStatus(); }
  void AbsoluteMove(const PtzPosition& target, double speed) override {
    camera_->AbsoluteMove(target, speed);
  }
  void Stop() override { camera_->StopMove(); }
  std::vector<Preset> GetPresets() override { return camera_->GetPresets(); }
  void GotoPreset(const std::string& token, double speed) override {
    camera_->GotoPreset(token, speed);
  }
  std::string SetPreset(const std::string& name) override { return camera_->SetPreset(name); }

 private:
  std::shared_ptr<SimCamera> camera_;
};

class SimFrameSource : public FrameSource {
 public:
  explicit SimFrameSource(std::shared_ptr<SimCamera> camera) : camera_(std::move(camera)) {}
  const std::string& camera_id() const override { return camera_->camera_id(); }
  void Start() override { camera_->StartFrames(); }
  void Stop() override { camera_->StopFrames(); }
  std::optional<Frame> Latest() const override { return camera_->Latest(); }
  std::optional<Frame> FrameAfter(Clock::time_point t, std::chrono::milliseconds timeout) override {
    return camera_->FrameAfter(t, timeout);
  }
  FrameSourceHealth Health() const override { return camera_->Health(); }

 private:
  std::shared_ptr<SimCamera> camera_;
};

}  // namespace

void SimCameraOptions::Check() const {
  if (!(time_scale > 0.0) || !std::isfinite(time_scale)) {
    throw std::invalid_argument("SimCameraOptions.time_scale: must be > 0, got " +
                                std::to_string(time_scale));
  }
  if (!(background_fps >= 0.0) || background_fps > 100.0) {
    throw std::invalid_argument("SimCameraOptions.background_fps: must be in [0, 100], got " +
                                std::to_string(background_fps));
  }
}

SimCamera::SimCamera(std::shared_ptr<const sim::Scenario> scenario,
                     std::shared_ptr<const sim::Renderer> renderer, const std::string& camera_id,
                     SimCameraOptions options)
    : scenario_(std::move(scenario)),
      renderer_(std::move(renderer)),
      camera_(FindOrThrow(*scenario_, camera_id)),
      options_((options.Check(), options)),
      wall_start_(Clock::now()),
      scenario_start_(options_.scenario_time.value_or(wall_start_)),
      mechanics_(camera_, camera_.seed, MechanicsOptions(options_), scenario_start_) {
  if (&renderer_->scenario() != scenario_.get()) {
    throw std::invalid_argument("SimCamera: the renderer was built on another scenario object");
  }
}

SimCamera::~SimCamera() { StopFrames(); }

sim::Clock::time_point SimCamera::ScenarioTimeAt(Clock::time_point wall) const {
  const std::chrono::duration<double> elapsed = wall - wall_start_;
  return scenario_start_ + std::chrono::duration_cast<sim::Clock::duration>(
                               elapsed * options_.time_scale);
}

Capabilities SimCamera::capabilities() const {
  Capabilities c;
  c.absolute_move = true;
  c.presets = true;
  c.move_status = true;
  c.position_readback = true;
  c.stream = true;  // frames come in-process (no URI)
  return c;
}

PtzStatus SimCamera::GetStatus() {
  const Clock::time_point now = Clock::now();
  const sim::PtzState s = mechanics_.StateAt(ScenarioTimeAt(now));
  PtzStatus status;
  status.position = {s.reported.pan_deg, s.reported.tilt_deg, s.reported.zoom};
  status.move_status = s.moving ? MoveStatus::kMoving : MoveStatus::kIdle;
  status.received_at = now;
  return status;
}

void SimCamera::AbsoluteMove(const PtzPosition& target, double speed) {
  const auto bad = [&](const std::string& what) {
    throw DriverError(ErrorKind::kFault, camera_.id, "AbsoluteMove", what, "InvalidPosition");
  };
  if (!std::isfinite(target.pan_deg) || target.pan_deg < -180.0 || target.pan_deg > 360.0) {
    bad("pan " + std::to_string(target.pan_deg) + " deg outside [-180, 360]");
  }
  if (!std::isfinite(target.tilt_deg) || target.tilt_deg < camera_.ptz.tilt_min_deg ||
      target.tilt_deg > camera_.ptz.tilt_max_deg) {
    bad("tilt " + std::to_string(target.tilt_deg) + " deg outside [" +
        std::to_string(camera_.ptz.tilt_min_deg) + ", " + std::to_string(camera_.ptz.tilt_max_deg) +
        "]");
  }
  if (!std::isfinite(target.zoom) || target.zoom < 0.0 || target.zoom > 1.0) {
    bad("zoom " + std::to_string(target.zoom) + " outside [0, 1]");
  }
  if (!std::isfinite(speed) || speed < 0.0 || speed > 1.0) {
    bad("speed " + std::to_string(speed) + " outside [0, 1]");
  }
  mechanics_.Command({target.pan_deg, target.tilt_deg, target.zoom}, ScenarioTimeAt(Clock::now()),
                     speed);
}

void SimCamera::StopMove() { mechanics_.Stop(ScenarioTimeAt(Clock::now())); }

std::vector<Preset> SimCamera::GetPresets() const {
  std::lock_guard lock(preset_mutex_);
  std::vector<Preset> out;
  for (const auto& [token, preset] : presets_) out.push_back(preset);
  return out;
}

void SimCamera::GotoPreset(const std::string& token, double speed) {
  std::optional<PtzPosition> position;
  {
    std::lock_guard lock(preset_mutex_);
    auto it = presets_.find(token);
    if (it == presets_.end()) {
      throw DriverError(ErrorKind::kFault, camera_.id, "GotoPreset", "no preset '" + token + "'",
                        "NoToken");
    }
    position = it->second.position;
  }
  AbsoluteMove(*position, speed);
}

std::string SimCamera::SetPreset(const std::string& name) {
  const PtzStatus status = GetStatus();
  std::lock_guard lock(preset_mutex_);
  for (auto& [token, preset] : presets_) {
    if (preset.name == name) {  // same name: overwrite, like most cameras
      preset.position = status.position;
      return token;
    }
  }
  const std::string token = std::to_string(next_preset_++);
  presets_[token] = Preset{token, name, status.position};
  return token;
}

Frame SimCamera::RenderNow() {
  std::lock_guard render_lock(render_mutex_);
  const Clock::time_point now = Clock::now();
  const sim::Clock::time_point t = ScenarioTimeAt(now);
  SimFrameTruth truth;
  truth.captured_at = now;
  truth.scenario_time = t;
  truth.state = mechanics_.StateAt(t);
  truth.pointing = sim::TruePointingFor(camera_, truth.state.true_pose);
  sim::RenderOptions options = renderer_->options();
  options.noise = options_.noise;
  options.jpeg = options_.jpeg;
  options.truth_mask = true;
  sim::RenderedFrame rendered = renderer_->Render(camera_, truth.pointing, t, options);
  truth.ice_epoch = rendered.ice_epoch;
  truth.truth_mask = rendered.truth_mask;

  Frame frame;
  frame.image = rendered.image;
  frame.captured_at = now;
  {
    std::lock_guard lock(frame_mutex_);
    frame.sequence = ++sequence_;
    truth.sequence = frame.sequence;
    latest_ = frame;
    truths_.push_back(std::move(truth));
    while (truths_.size() > kTruthsKept) truths_.pop_front();
  }
  frame_cv_.notify_all();
  return frame;
}

void SimCamera::StartFrames() {
  std::lock_guard lock(reader_mutex_);
  if (options_.background_fps <= 0.0 || reader_.joinable()) return;
  stop_reader_ = false;
  reader_ = std::thread([this] { ReaderLoop(); });
}

void SimCamera::StopFrames() {
  std::thread reader;
  {
    std::lock_guard lock(reader_mutex_);
    stop_reader_ = true;
    reader = std::move(reader_);
  }
  stop_cv_.notify_all();
  if (reader.joinable()) reader.join();
}

void SimCamera::ReaderLoop() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / options_.background_fps));
  auto next = std::chrono::steady_clock::now();
  std::unique_lock lock(reader_mutex_);
  while (!stop_reader_) {
    lock.unlock();
    RenderNow();
    lock.lock();
    next += period;
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // rendering slower than the rate: no catch-up burst
    stop_cv_.wait_until(lock, next, [this] { return stop_reader_; });
  }
}

std::optional<Frame> SimCamera::Latest() const {
  std::lock_guard lock(frame_mutex_);
  return latest_;
}

std::optional<Frame> SimCamera::FrameAfter(Clock::time_point t, std::chrono::milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  {
    std::unique_lock lock(frame_mutex_);
    if (latest_ && latest_->captured_at > t) return latest_;
  }
  // A frame must show the scene strictly after t: wait until then, then render one.
  while (Clock::now() <= t) {
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::min<Clock::duration>(t - Clock::now() + std::chrono::microseconds(1),
                                                         deadline - Clock::now()));
  }
  {
    std::unique_lock lock(frame_mutex_);
    if (latest_ && latest_->captured_at > t) return latest_;
  }
  Frame f = RenderNow();
  if (f.captured_at <= t) return std::nullopt;  // cannot happen with a monotonic system clock
  return f;
}

FrameSourceHealth SimCamera::Health() const {
  std::lock_guard lock(frame_mutex_);
  FrameSourceHealth h;
  h.connected = true;
  h.frames = sequence_;
  if (latest_) h.last_frame_at = latest_->captured_at;
  return h;
}

std::optional<SimFrameTruth> SimCamera::TruthFor(std::uint64_t sequence) const {
  std::lock_guard lock(frame_mutex_);
  for (const auto& t : truths_) {
    if (t.sequence == sequence) return t;
  }
  return std::nullopt;
}

std::shared_ptr<PtzDriver> SimCamera::MakePtzDriver() {
  return std::make_shared<SimPtzDriver>(shared_from_this());
}

std::shared_ptr<FrameSource> SimCamera::MakeFrameSource() {
  return std::make_shared<SimFrameSource>(shared_from_this());
}

std::vector<std::shared_ptr<SimCamera>> MakeSimCameras(std::shared_ptr<const sim::Scenario> scenario,
                                                       const SimCameraOptions& options) {
  auto renderer = std::make_shared<const sim::Renderer>(*scenario);
  std::vector<std::shared_ptr<SimCamera>> out;
  for (const auto& c : scenario->cameras) {
    out.push_back(std::make_shared<SimCamera>(scenario, renderer, c.id, options));
  }
  return out;
}

}  // namespace icewatch::drivers
