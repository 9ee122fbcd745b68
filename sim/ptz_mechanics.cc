#include "sim/ptz_mechanics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace icewatch::sim {
namespace {

constexpr double kStallFraction = 0.6;

double WrapDeg(double deg) {  // -> (-180, 180]
  double w = std::fmod(deg, 360.0);
  if (w <= -180.0) w += 360.0;
  if (w > 180.0) w -= 360.0;
  return w;
}

double Quantise(double value, double resolution) {
  if (resolution <= 0.0) return value;
  return std::round(value / resolution) * resolution;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// SplitMix64: a small, portable generator, so draws are identical across standard libraries.
std::uint64_t SplitMix(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
double Uniform01(std::uint64_t& state) {  // (0, 1)
  return (static_cast<double>(SplitMix(state) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

}  // namespace

PtzMechanics::PtzMechanics(const ScenarioCamera& camera, unsigned seed, Options options,
                           Clock::time_point start)
    : camera_(camera), seed_(seed), options_(options) {
  options_.Check();
  move_.start = move_.target = Clamp(PtzPose{});
  move_.t0 = start - std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(camera_.ptz.settle_s + 1.0));
  move_.random_error = DrawError(0);
}

PtzPose PtzMechanics::Clamp(const PtzPose& pose) const {
  PtzPose out;
  out.pan_deg = WrapDeg(pose.pan_deg);
  out.tilt_deg = std::clamp(pose.tilt_deg, camera_.ptz.tilt_min_deg, camera_.ptz.tilt_max_deg);
  out.zoom = std::clamp(pose.zoom, 0.0, 1.0);
  return out;
}

PointingError PtzMechanics::DrawError(std::uint64_t move_index) const {
  PointingError e;
  if (!options_.pointing_error) return e;
  std::uint64_t state = (static_cast<std::uint64_t>(seed_) << 32) ^ (move_index * 0xD1B54A32D192ED03ULL);
  // Box-Muller: two independent standard normals.
  const double u1 = Uniform01(state);
  const double u2 = Uniform01(state);
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double sigma = camera_.ptz.repeatability_deg;
  e.pan_deg = sigma * r * std::cos(2.0 * std::numbers::pi * u2);
  e.tilt_deg = sigma * r * std::sin(2.0 * std::numbers::pi * u2);
  return e;
}

double PtzMechanics::MoveDurationS(const PtzPose& from, const PtzPose& to, double speed) const {
  if (!(speed > 0.0)) speed = 1.0;
  speed = std::min(speed, 1.0);
  const PtzPose a = Clamp(from);
  const PtzPose b = Clamp(to);
  const auto& p = camera_.ptz;
  double d = 0.0;
  if (p.pan_speed_dps > 0) d = std::max(d, std::abs(WrapDeg(b.pan_deg - a.pan_deg)) / (p.pan_speed_dps * speed));
  if (p.tilt_speed_dps > 0) d = std::max(d, std::abs(b.tilt_deg - a.tilt_deg) / (p.tilt_speed_dps * speed));
  d = std::max(d, std::abs(b.zoom - a.zoom) * p.zoom_full_range_s / speed);
  return d;
}

PtzPose PtzMechanics::NominalAt(const Move& move, Clock::time_point t) const {
  const double elapsed = std::max(0.0, Seconds(t - move.t0));
  const auto& p = camera_.ptz;
  auto axis = [&](double from, double delta, double rate) {
    if (delta == 0.0) return from;
    double frac = rate > 0.0 ? std::min(1.0, elapsed * rate / std::abs(delta)) : 1.0;
    if (move.stalls) frac = std::min(frac, kStallFraction);
    return from + delta * frac;
  };
  // Each axis moves at its own speed (scaled like the whole move).
  const double full = MoveDurationS(move.start, move.target, 1.0);
  const double scale = (move.duration_s > 0.0 && full > 0.0) ? full / move.duration_s : 1.0;
  PtzPose out;
  out.pan_deg = WrapDeg(axis(move.start.pan_deg, WrapDeg(move.target.pan_deg - move.start.pan_deg),
                             p.pan_speed_dps * scale));
  out.tilt_deg = axis(move.start.tilt_deg, move.target.tilt_deg - move.start.tilt_deg,
                      p.tilt_speed_dps * scale);
  const double zoom_rate = p.zoom_full_range_s > 0.0 ? scale / p.zoom_full_range_s : 0.0;
  out.zoom = axis(move.start.zoom, move.target.zoom - move.start.zoom, zoom_rate);
  return out;
}

void PtzMechanics::Command(const PtzPose& target, Clock::time_point t, double speed) {
  if (!(speed > 0.0)) speed = 1.0;
  speed = std::min(speed, 1.0);
  std::lock_guard lock(mutex_);
  const PtzPose here = NominalAt(move_, t);
  Move next;
  next.start = here;
  next.target = Clamp(target);
  next.t0 = t;
  next.duration_s = MoveDurationS(here, next.target, speed);
  next.stalls = never_reaches_;
  next.random_error = DrawError(++move_index_);
  const double dpan = WrapDeg(next.target.pan_deg - here.pan_deg);
  const double dtilt = next.target.tilt_deg - here.tilt_deg;
  next.pan_dir = dpan > 0.0 ? 1 : (dpan < 0.0 ? -1 : move_.pan_dir);
  next.tilt_dir = dtilt > 0.0 ? 1 : (dtilt < 0.0 ? -1 : move_.tilt_dir);
  move_ = next;
}

void PtzMechanics::Stop(Clock::time_point t) {
  std::lock_guard lock(mutex_);
  const PtzPose here = NominalAt(move_, t);
  move_.start = move_.target = here;
  move_.t0 = t;
  move_.duration_s = 0.0;
  move_.stalls = false;
}

void PtzMechanics::Reset(Clock::time_point t) {
  std::lock_guard lock(mutex_);
  Move home;
  home.start = home.target = Clamp(PtzPose{});
  home.t0 = t - std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double>(camera_.ptz.settle_s + 1.0));
  home.random_error = DrawError(++move_index_);
  move_ = home;
}

void PtzMechanics::SetNeverReachesTarget(bool enabled) {
  std::lock_guard lock(mutex_);
  never_reaches_ = enabled;
}

bool PtzMechanics::never_reaches_target() const {
  std::lock_guard lock(mutex_);
  return never_reaches_;
}

PtzState PtzMechanics::StateAt(Clock::time_point t) const {
  std::lock_guard lock(mutex_);
  PtzState s;
  s.commanded = move_.target;
  s.nominal = NominalAt(move_, t);
  s.move_index = move_index_;
  const double elapsed = Seconds(t - move_.t0);
  s.moving = move_.stalls || elapsed < move_.duration_s + camera_.ptz.settle_s;
  s.in_motion = move_.stalls || elapsed < move_.duration_s;
  const double res = camera_.ptz.report_resolution_deg;
  s.reported.pan_deg = WrapDeg(Quantise(s.nominal.pan_deg, res));
  s.reported.tilt_deg = Quantise(s.nominal.tilt_deg, res);
  s.reported.zoom = Quantise(s.nominal.zoom, 0.001);
  s.error = move_.random_error;
  if (options_.backlash) {
    s.error.pan_deg += 0.5 * camera_.ptz.backlash_deg * move_.pan_dir;
    s.error.tilt_deg += 0.5 * camera_.ptz.backlash_deg * move_.tilt_dir;
  }
  if (options_.wind && camera_.wind.jitter_deg > 0.0 && camera_.wind.period_s > 0.0) {
    // Two incommensurate sinusoids per axis, phases from the seed: smooth and bounded.
    std::uint64_t state = 0xA5A5A5A5ULL ^ seed_;
    const double ph1 = 2.0 * std::numbers::pi * Uniform01(state);
    const double ph2 = 2.0 * std::numbers::pi * Uniform01(state);
    const double tau = Seconds(t.time_since_epoch());
    const double w = 2.0 * std::numbers::pi / camera_.wind.period_s;
    const double a = camera_.wind.jitter_deg;
    s.error.pan_deg += a * (0.7 * std::sin(w * tau + ph1) + 0.3 * std::sin(2.31 * w * tau + ph2));
    s.error.tilt_deg += 0.5 * a * std::sin(0.77 * w * tau + ph2);
  }
  s.true_pose.pan_deg = WrapDeg(s.nominal.pan_deg + s.error.pan_deg);
  s.true_pose.tilt_deg = s.nominal.tilt_deg + s.error.tilt_deg;
  s.true_pose.zoom = s.nominal.zoom;
  return s;
}

}  // namespace icewatch::sim
