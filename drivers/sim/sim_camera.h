// An in-process simulated PTZ camera: PtzDriver + FrameSource over sim::PtzMechanics and
// sim::Renderer (DESIGN.md section 7). Moves run on a scaled clock (time_scale scenario seconds
// per wall second) so tests can run patrols fast; a fixed scenario time selects the ice epoch.
// Frames are rendered on demand (FrameAfter) or by an optional background thread.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "drivers/frame_source.h"
#include "drivers/ptz_driver.h"
#include "sim/ptz_mechanics.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::drivers {

struct SimCameraOptions {
  double time_scale = 1.0;  // scenario seconds per wall second (mechanics, wind, animation)
  // Scenario time at start; the ice epoch in force then is what the camera sees (plus the
  // elapsed scaled time). Unset: the wall clock at start.
  std::optional<sim::Clock::time_point> scenario_time;
  double background_fps = 0.0;  // > 0: a reader thread renders at this rate; 0: on demand only
  bool noise = true;            // sensor noise
  bool jpeg = true;             // JPEG artefacts at the scenario's quality
  bool exact_mechanics = false;  // no per-move error, backlash or wind (mount truth still applies)
  void Check() const;           // throws std::invalid_argument naming the field
};

// What the simulator knows about one delivered frame: the oracle for tests.
struct SimFrameTruth {
  std::uint64_t sequence = 0;
  Clock::time_point captured_at;        // wall clock: the pose was sampled at this instant
  sim::Clock::time_point scenario_time;  // the time the frame shows
  sim::PtzState state;                   // the head at that instant
  sim::TruePointing pointing;            // how the camera really pointed
  int ice_epoch = -1;
  cv::Mat truth_mask;                    // 0 sky, 1 land, 2 water, 3 ice
};

// The simulated camera's state. PtzDriver::Stop and FrameSource::Stop share a signature, so the
// two interfaces are thin adapters over this (MakePtzDriver / MakeFrameSource).
class SimCamera : public std::enable_shared_from_this<SimCamera> {
 public:
  // renderer must be built on *scenario; several cameras may share one (it is thread-safe).
  SimCamera(std::shared_ptr<const sim::Scenario> scenario,
            std::shared_ptr<const sim::Renderer> renderer, const std::string& camera_id,
            SimCameraOptions options = {});
  ~SimCamera();
  SimCamera(const SimCamera&) = delete;
  SimCamera& operator=(const SimCamera&) = delete;

  const std::string& camera_id() const { return camera_.id; }

  // PTZ side (DriverError kFault for bad targets or unknown presets, as a camera would).
  Capabilities capabilities() const;
  PtzStatus GetStatus();
  void AbsoluteMove(const PtzPosition& target, double speed);
  void StopMove();
  std::vector<Preset> GetPresets() const;
  void GotoPreset(const std::string& token, double speed);
  std::string SetPreset(const std::string& name);

  // Frame side.
  void StartFrames();
  void StopFrames();
  std::optional<Frame> Latest() const;
  std::optional<Frame> FrameAfter(Clock::time_point t, std::chrono::milliseconds timeout);
  FrameSourceHealth Health() const;

  std::shared_ptr<PtzDriver> MakePtzDriver();
  std::shared_ptr<FrameSource> MakeFrameSource();

  // The truth of a recently delivered frame (the last 4 are kept).
  std::optional<SimFrameTruth> TruthFor(std::uint64_t sequence) const;
  // The scenario time corresponding to a wall time (the scaled clock).
  sim::Clock::time_point ScenarioTimeAt(Clock::time_point wall) const;
  sim::PtzMechanics& mechanics() { return mechanics_; }
  const sim::ScenarioCamera& scenario_camera() const { return camera_; }

 private:
  Frame RenderNow();
  void ReaderLoop();

  std::shared_ptr<const sim::Scenario> scenario_;
  std::shared_ptr<const sim::Renderer> renderer_;
  sim::ScenarioCamera camera_;
  SimCameraOptions options_;
  Clock::time_point wall_start_;
  sim::Clock::time_point scenario_start_;
  sim::PtzMechanics mechanics_;

  mutable std::mutex preset_mutex_;
  std::map<std::string, Preset> presets_;
  int next_preset_ = 1;

  std::mutex render_mutex_;  // one render at a time per camera
  mutable std::mutex frame_mutex_;
  std::condition_variable frame_cv_;
  std::optional<Frame> latest_;
  std::deque<SimFrameTruth> truths_;
  std::uint64_t sequence_ = 0;

  std::mutex reader_mutex_;
  std::thread reader_;
  bool stop_reader_ = false;
  std::condition_variable stop_cv_;
};

// One camera per scenario camera, all sharing one renderer.
std::vector<std::shared_ptr<SimCamera>> MakeSimCameras(std::shared_ptr<const sim::Scenario> scenario,
                                                       const SimCameraOptions& options);

}  // namespace icewatch::drivers
