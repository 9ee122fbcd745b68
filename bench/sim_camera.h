// A simulated camera for the benchmarks: the scenario's PTZ mechanics (real pointing errors) and
// the renderer, with a simulated clock. The measuring side only sees what a camera delivers: the
// reported pose and the frame. The truth is kept beside it for the scorer.
#pragma once

#include <memory>

#include "sim/ptz_mechanics.h"
#include "sim/renderer.h"
#include "sim/scenario.h"

namespace icewatch::bench {

struct Capture {
  sim::PtzPose reported;      // what the camera says (measuring side)
  sim::RenderedFrame frame;   // image (measuring side) + truth mask and pointing (scorer)
};

class SimCamera {
 public:
  SimCamera(const sim::ScenarioCamera& camera, const sim::Renderer& renderer, unsigned seed,
            sim::PtzMechanics::Options mechanics, sim::Clock::time_point start);

  // Commands the move, waits until the head is idle (simulated time), renders one frame.
  Capture MoveAndCapture(const sim::PtzPose& target, const sim::RenderOptions& render);
  // Moves and waits until idle without a frame (e.g. to approach a pose from one side).
  void MoveTo(const sim::PtzPose& target);
  // Renders another frame where the head is now (the clock advances by dt_s).
  Capture CaptureAgain(const sim::RenderOptions& render, double dt_s = 0.2);
  // Jumps the clock (e.g. to the next ice epoch); the head stays where it is.
  void SetTime(sim::Clock::time_point t);
  sim::Clock::time_point now() const { return now_; }
  const sim::ScenarioCamera& camera() const { return camera_; }

 private:
  Capture Shoot(const sim::RenderOptions& render);
  const sim::ScenarioCamera& camera_;
  const sim::Renderer& renderer_;
  std::unique_ptr<sim::PtzMechanics> mechanics_;  // holds a mutex: not movable
  sim::Clock::time_point now_;
  unsigned shots_ = 0;
  unsigned seed_;
};

}  // namespace icewatch::bench
