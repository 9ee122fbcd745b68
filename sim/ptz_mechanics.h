// The mechanics of a simulated PTZ head (DESIGN.md section 7): moves at the scenario's speeds,
// reports the commanded position quantised, MOVING until the move ends plus settle_s, and really
// points at commanded + per-move random error + backlash + wind sway.
// Everything is a pure function of (seed, command history, time), so a fake or scaled clock
// gives reproducible results. Thread-safe: one mutex guards the command history.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>

#include "sim/scenario.h"

namespace icewatch::sim {

// A pan/tilt/zoom pose in the camera's own frame: degrees (pan clockwise positive, tilt
// positive looking down), zoom normalised 0..1.
struct PtzPose {
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
  double zoom = 0.0;
};

// The pointing error of the head in its own pan/tilt axes, degrees.
struct PointingError {
  double pan_deg = 0.0;
  double tilt_deg = 0.0;
};

struct PtzState {
  PtzPose reported;        // what the camera says: current nominal pose quantised to
                           // report_resolution_deg (the commanded pose once arrived)
  bool moving = false;     // true until the move ends plus settle_s
  bool in_motion = false;  // the head itself still travels (the move, not the settle)
  PtzPose commanded;       // the last target (clamped to the ranges)
  PtzPose nominal;         // where the head is along its path, without errors
  PointingError error;     // total error now: per-move + backlash + wind
  PtzPose true_pose;       // nominal + error: where the head really points (camera frame)
  std::uint64_t move_index = 0;  // moves commanded since construction (resets count too)
};

class PtzMechanics {
 public:
  struct Options {
    bool pointing_error = true;  // per-move random error (repeatability_deg, 1 sigma)
    bool backlash = true;        // +-backlash_deg/2 by direction of approach, per axis
    bool wind = true;            // smooth sway, amplitude jitter_deg, period period_s
    void Check() const {}
  };

  // The head starts at home (pan 0, tilt 0, zoom 0 clamped to ranges), idle, at time start.
  PtzMechanics(const ScenarioCamera& camera, unsigned seed, Options options,
               Clock::time_point start = Clock::time_point{});
  PtzMechanics(const ScenarioCamera& camera, unsigned seed)
      : PtzMechanics(camera, seed, Options{}) {}

  // Starts a move from wherever the head is at time t to target (tilt clamped to the tilt range,
  // zoom to 0..1, pan wrapped to (-180, 180]). speed is 0..1 of the scenario's speeds (0 -> 1).
  // Axes move independently at their speeds; the move ends when the slowest axis arrives.
  void Command(const PtzPose& target, Clock::time_point t, double speed = 1.0);
  // Stops the head where it is at t (the new commanded pose), then settles.
  void Stop(Clock::time_point t);
  // Reboot: the head is at home, idle, with a fresh error state, from t.
  void Reset(Clock::time_point t);
  // Fault: moves commanded while set stall at 60% of the way and report MOVING forever.
  void SetNeverReachesTarget(bool enabled);
  bool never_reaches_target() const;

  PtzState StateAt(Clock::time_point t) const;

  // Duration of a move from `from` to `to` at full speed (without settling), seconds.
  double MoveDurationS(const PtzPose& from, const PtzPose& to, double speed = 1.0) const;

  const ScenarioCamera& camera() const { return camera_; }

 private:
  struct Move {
    PtzPose start;
    PtzPose target;
    Clock::time_point t0;
    double duration_s = 0.0;
    bool stalls = false;
    PointingError random_error;  // drawn per move
    int pan_dir = 1;             // direction of approach per axis (+1 or -1)
    int tilt_dir = 1;
  };
  PtzPose NominalAt(const Move& move, Clock::time_point t) const;
  PtzPose Clamp(const PtzPose& pose) const;
  PointingError DrawError(std::uint64_t move_index) const;

  ScenarioCamera camera_;
  unsigned seed_;
  Options options_;
  mutable std::mutex mutex_;
  Move move_;
  std::uint64_t move_index_ = 0;
  bool never_reaches_ = false;
};

}  // namespace icewatch::sim
