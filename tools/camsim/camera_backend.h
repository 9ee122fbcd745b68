// What camsim's protocol front-ends need from a simulated camera head: PTZ state, moves and
// frames. The scenario-driven implementation sits on sim/ (mechanics + renderer); a small
// kinematic one serves tests that must not depend on the renderer.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>

#include "sim/scenario.h"

namespace icewatch::camsim {

using Clock = std::chrono::system_clock;

// The scene clock: scenario time = start + scale * (monotonic time elapsed since construction).
class SceneClock {
 public:
  SceneClock(Clock::time_point start, double scale);
  Clock::time_point Now() const;
  double scale() const { return scale_; }

 private:
  Clock::time_point start_;
  std::chrono::steady_clock::time_point steady_start_;
  double scale_;
};

// A reported PTZ position in the camera's own frame: degrees (pan clockwise, tilt positive
// looking down) and zoom 0..1.
struct PtzPose {
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
  double zoom = 0.0;
};

struct PtzState {
  PtzPose reported;     // quantised to the head's report resolution
  bool moving = false;  // MOVING until the move ends plus the settle time
};

struct PtzLimits {
  double pan_min_deg = -180.0;
  double pan_max_deg = 180.0;
  double tilt_min_deg = -5.0;
  double tilt_max_deg = 90.0;
};

class CameraBackend {
 public:
  virtual ~CameraBackend() = default;

  virtual const std::string& id() const = 0;
  virtual PtzLimits limits() const = 0;
  virtual PtzState StateAt(Clock::time_point t) = 0;
  // Starts a move to target (clamped to the limits); speed is 0..1 of the head's maximum.
  virtual void MoveTo(const PtzPose& target, double speed, Clock::time_point t) = 0;
  virtual void Stop(Clock::time_point t) = 0;
  // Reboot: the head forgets its position and returns to home (0, 0, 0) instantly.
  virtual void Reset(Clock::time_point t) = 0;
  // Fault: the head keeps reporting MOVING and stops short of its target.
  virtual void SetNeverReach(bool on) = 0;
  // What the camera really sees at t, BGR 8UC3 at the sensor size. May reuse a cached frame
  // when neither the pointing nor the scene changed. Thread-safe.
  virtual cv::Mat Frame(Clock::time_point t) = 0;
  virtual cv::Size frame_size() const = 0;
};

// Clamps a target to the limits (pan wrapped to (-180, 180]).
PtzPose ClampToLimits(const PtzPose& target, const PtzLimits& limits);

// A simple head: straight-line moves at fixed speeds, settle time, quantised reports, and a
// synthetic test-card frame that shows the reported pose. Deterministic; for tests.
class KinematicBackend : public CameraBackend {
 public:
  struct Options {
    std::string id = "cam";
    PtzLimits limits;
    double pan_speed_dps = 120.0;
    double tilt_speed_dps = 60.0;
    double zoom_full_range_s = 4.0;
    double settle_s = 0.2;
    double report_resolution_deg = 0.01;
    cv::Size frame_size{640, 360};
  };
  explicit KinematicBackend(Options options);

  const std::string& id() const override { return options_.id; }
  PtzLimits limits() const override { return options_.limits; }
  PtzState StateAt(Clock::time_point t) override;
  void MoveTo(const PtzPose& target, double speed, Clock::time_point t) override;
  void Stop(Clock::time_point t) override;
  void Reset(Clock::time_point t) override;
  void SetNeverReach(bool on) override;
  cv::Mat Frame(Clock::time_point t) override;
  cv::Size frame_size() const override { return options_.frame_size; }

 private:
  PtzPose PoseAtLocked(Clock::time_point t, bool* moving) const;

  Options options_;
  std::mutex mutex_;
  PtzPose from_;
  PtzPose to_;
  Clock::time_point start_;
  double duration_s_ = 0.0;
  bool never_reach_ = false;
};

}  // namespace icewatch::camsim

namespace icewatch::sim {
class Renderer;
}

namespace icewatch::camsim {

// The backend of one scenario camera: sim::PtzMechanics for the head, sim::Renderer for the
// frames (rendered at the true pointing; reused while the pointing moved less than 0.002 deg;
// a head at rest whose pointing only the wind moves is rendered at most every
// min_render_interval_s of wall time, to keep the CPU modest; a travelling head every frame,
// at half resolution scaled up).
std::unique_ptr<CameraBackend> MakeScenarioBackend(const sim::ScenarioCamera& camera,
                                                   std::shared_ptr<const sim::Renderer> renderer,
                                                   Clock::time_point start,
                                                   double min_render_interval_s = 0.4);

}  // namespace icewatch::camsim
