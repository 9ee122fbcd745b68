#include "tools/camsim/camera_backend.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace icewatch::camsim {

SceneClock::SceneClock(Clock::time_point start, double scale)
    : start_(start), steady_start_(std::chrono::steady_clock::now()), scale_(scale) {}

Clock::time_point SceneClock::Now() const {
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - steady_start_;
  return start_ + std::chrono::duration_cast<Clock::duration>(elapsed * scale_);
}

namespace {

double WrapPan(double pan_deg) {  // -> (-180, 180], as sim::PtzMechanics
  double p = std::fmod(pan_deg, 360.0);
  if (p <= -180.0) p += 360.0;
  if (p > 180.0) p -= 360.0;
  return p;
}

double Quantise(double value, double step) {
  return step > 0 ? std::round(value / step) * step : value;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

PtzPose ClampToLimits(const PtzPose& target, const PtzLimits& limits) {
  PtzPose out;
  out.pan_deg = std::clamp(WrapPan(target.pan_deg), limits.pan_min_deg, limits.pan_max_deg);
  out.tilt_deg = std::clamp(target.tilt_deg, limits.tilt_min_deg, limits.tilt_max_deg);
  out.zoom = std::clamp(target.zoom, 0.0, 1.0);
  return out;
}

KinematicBackend::KinematicBackend(Options options) : options_(std::move(options)) {}

PtzPose KinematicBackend::PoseAtLocked(Clock::time_point t, bool* moving) const {
  const double elapsed = Seconds(t - start_);
  double f = duration_s_ > 0 ? std::clamp(elapsed / duration_s_, 0.0, 1.0) : 1.0;
  if (never_reach_) f = std::min(f, 0.9);  // stuck short of the target
  PtzPose p;
  p.pan_deg = from_.pan_deg + f * (to_.pan_deg - from_.pan_deg);
  p.tilt_deg = from_.tilt_deg + f * (to_.tilt_deg - from_.tilt_deg);
  p.zoom = from_.zoom + f * (to_.zoom - from_.zoom);
  if (moving) *moving = never_reach_ || elapsed < duration_s_ + options_.settle_s;
  return p;
}

PtzState KinematicBackend::StateAt(Clock::time_point t) {
  std::lock_guard lock(mutex_);
  PtzState s;
  const PtzPose p = PoseAtLocked(t, &s.moving);
  s.reported.pan_deg = Quantise(p.pan_deg, options_.report_resolution_deg);
  s.reported.tilt_deg = Quantise(p.tilt_deg, options_.report_resolution_deg);
  s.reported.zoom = Quantise(p.zoom, 0.001);
  return s;
}

void KinematicBackend::MoveTo(const PtzPose& target, double speed, Clock::time_point t) {
  std::lock_guard lock(mutex_);
  from_ = PoseAtLocked(t, nullptr);
  to_ = ClampToLimits(target, options_.limits);
  speed = std::clamp(speed, 0.01, 1.0);
  const double pan_s = std::abs(to_.pan_deg - from_.pan_deg) / (options_.pan_speed_dps * speed);
  const double tilt_s = std::abs(to_.tilt_deg - from_.tilt_deg) / (options_.tilt_speed_dps * speed);
  const double zoom_s = std::abs(to_.zoom - from_.zoom) * options_.zoom_full_range_s / speed;
  duration_s_ = std::max({pan_s, tilt_s, zoom_s});
  start_ = t;
}

void KinematicBackend::Stop(Clock::time_point t) {
  std::lock_guard lock(mutex_);
  from_ = to_ = PoseAtLocked(t, nullptr);
  duration_s_ = 0.0;
  start_ = t;
}

void KinematicBackend::Reset(Clock::time_point t) {
  std::lock_guard lock(mutex_);
  from_ = to_ = PtzPose{};
  duration_s_ = 0.0;
  start_ = t;
}

void KinematicBackend::SetNeverReach(bool on) {
  std::lock_guard lock(mutex_);
  never_reach_ = on;
}

cv::Mat KinematicBackend::Frame(Clock::time_point t) {
  const PtzState s = StateAt(t);
  cv::Mat img(options_.frame_size, CV_8UC3, cv::Scalar(90, 120, 60));
  // A test card whose content moves with the pose, so tests can tell frames apart.
  const int x = static_cast<int>((s.reported.pan_deg + 180.0) / 360.0 * img.cols);
  cv::line(img, {x, 0}, {x, img.rows - 1}, cv::Scalar(255, 255, 255), 3);
  char text[96];
  std::snprintf(text, sizeof(text), "%s pan %.2f tilt %.2f zoom %.3f", options_.id.c_str(),
                s.reported.pan_deg, s.reported.tilt_deg, s.reported.zoom);
  cv::putText(img, text, {10, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 2);
  return img;
}

}  // namespace icewatch::camsim
