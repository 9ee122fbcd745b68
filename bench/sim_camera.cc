#include "bench/sim_camera.h"

#include <chrono>

namespace icewatch::bench {

namespace {
sim::Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<sim::Clock::duration>(std::chrono::duration<double>(s));
}
}  // namespace

SimCamera::SimCamera(const sim::ScenarioCamera& camera, const sim::Renderer& renderer,
                     unsigned seed, sim::PtzMechanics::Options mechanics,
                     sim::Clock::time_point start)
    : camera_(camera),
      renderer_(renderer),
      mechanics_(std::make_unique<sim::PtzMechanics>(camera, seed, mechanics, start)),
      now_(start),
      seed_(seed) {}

Capture SimCamera::MoveAndCapture(const sim::PtzPose& target, const sim::RenderOptions& render) {
  MoveTo(target);
  return Shoot(render);
}

void SimCamera::MoveTo(const sim::PtzPose& target) {
  mechanics_->Command(target, now_);
  const sim::PtzState s0 = mechanics_->StateAt(now_);
  const double move_s = mechanics_->MoveDurationS(s0.nominal, s0.commanded);
  now_ += Seconds(move_s + camera_.ptz.settle_s + 0.05);
  // The mechanics decide when the head is idle; step until it says so (bounded).
  for (int i = 0; i < 100 && mechanics_->StateAt(now_).moving; ++i) now_ += Seconds(0.1);
}

Capture SimCamera::CaptureAgain(const sim::RenderOptions& render, double dt_s) {
  now_ += Seconds(dt_s);
  return Shoot(render);
}

void SimCamera::SetTime(sim::Clock::time_point t) { now_ = t; }

Capture SimCamera::Shoot(const sim::RenderOptions& render) {
  const sim::PtzState state = mechanics_->StateAt(now_);
  Capture c;
  c.reported = state.reported;
  sim::PtzPose head = state.nominal;
  sim::PointingError err = state.error;
  sim::RenderOptions opts = render;
  opts.noise_seed = render.noise_seed * 1000003ULL + seed_ * 7919ULL + (++shots_);
  c.frame = renderer_.Render(camera_, sim::TruePointingFor(camera_, head, err), now_, opts);
  return c;
}

}  // namespace icewatch::bench
