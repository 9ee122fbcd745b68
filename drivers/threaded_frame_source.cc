#include "drivers/threaded_frame_source.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace icewatch::drivers {

void ReconnectOptions::Check() const {
  if (initial_backoff.count() <= 0 || max_backoff < initial_backoff) {
    throw std::invalid_argument("reconnect: need initial_backoff > 0 and max_backoff >= initial");
  }
  if (!(jitter >= 0.0 && jitter < 1.0)) {
    throw std::invalid_argument("reconnect: jitter must be in [0, 1), got " +
                                std::to_string(jitter));
  }
}

void FrameWatchOptions::Check() const {
  reconnect.Check();
  if (stall_after.count() <= 0) throw std::invalid_argument("frames: stall_after must be > 0 ms");
  if (frozen_after.count() < 0) throw std::invalid_argument("frames: frozen_after must be >= 0");
  if (!(frozen_threshold >= 0.0)) throw std::invalid_argument("frames: frozen_threshold >= 0");
}

std::chrono::milliseconds BackoffDelay(int attempt, const ReconnectOptions& options,
                                       std::mt19937& rng) {
  const double base = static_cast<double>(options.initial_backoff.count()) *
                      std::pow(2.0, std::clamp(attempt, 0, 30));
  const double capped = std::min(base, static_cast<double>(options.max_backoff.count()));
  std::uniform_real_distribution<double> u(1.0 - options.jitter, 1.0 + options.jitter);
  return std::chrono::milliseconds(static_cast<long long>(std::llround(capped * u(rng))));
}

std::string RedactUrl(const std::string& url) {
  const auto scheme = url.find("://");
  if (scheme == std::string::npos) return url;
  const auto at = url.find('@', scheme + 3);
  const auto slash = url.find('/', scheme + 3);
  if (at == std::string::npos || (slash != std::string::npos && at > slash)) return url;
  return url.substr(0, scheme + 3) + url.substr(at + 1);
}

ThreadedFrameSource::ThreadedFrameSource(std::string camera_id, std::string description,
                                         FrameWatchOptions options)
    : camera_id_(std::move(camera_id)), description_(std::move(description)), options_(options) {
  options_.Check();
}

ThreadedFrameSource::~ThreadedFrameSource() {
  // Subclasses must call Stop() in their destructor (Close is virtual); this is a safety net.
  if (thread_.joinable()) {
    stop_ = true;
    stop_cv_.notify_all();
    thread_.join();
  }
}

void ThreadedFrameSource::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    started_ = std::chrono::steady_clock::now();
  }
  thread_ = std::thread([this] { Run(); });
}

void ThreadedFrameSource::Stop() {
  stop_ = true;
  stop_cv_.notify_all();
  frame_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ThreadedFrameSource::InterruptibleSleep(std::chrono::milliseconds d) {
  std::unique_lock<std::mutex> lock(mutex_);
  stop_cv_.wait_for(lock, d, [this] { return stop_.load(); });
}

std::optional<Frame> ThreadedFrameSource::Latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

std::optional<Frame> ThreadedFrameSource::FrameAfter(Clock::time_point t,
                                                     std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  const bool ok = frame_cv_.wait_for(
      lock, timeout, [&] { return stop_.load() || (latest_ && latest_->captured_at > t); });
  if (!ok || !latest_ || latest_->captured_at <= t) return std::nullopt;
  return latest_;
}

FrameSourceHealth ThreadedFrameSource::Health() const {
  std::lock_guard<std::mutex> lock(mutex_);
  FrameSourceHealth h = health_;
  const auto now = std::chrono::steady_clock::now();
  const auto since = latest_ ? last_frame_steady_ : started_;
  h.stalled = thread_.joinable() && now - since > options_.stall_after;
  h.frozen = frozen_;
  return h;
}

void ThreadedFrameSource::Publish(cv::Mat image) {
  const auto now_steady = std::chrono::steady_clock::now();
  cv::Mat grey, thumb;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  cv::resize(grey, thumb, cv::Size(64, 36), 0, 0, cv::INTER_AREA);
  thumb.convertTo(thumb, CV_32F);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool same = !thumbnail_.empty() &&
                      cv::mean(cv::abs(thumb - thumbnail_))[0] <= options_.frozen_threshold;
    if (!same || thumbnail_.empty()) last_change_ = now_steady;
    thumbnail_ = thumb;
    const bool was_frozen = frozen_;
    frozen_ =
        options_.frozen_after.count() > 0 && now_steady - last_change_ > options_.frozen_after;
    if (frozen_ && !was_frozen) {
      spdlog::warn("[{}] stream {} frozen: identical frames for {} ms", camera_id_, description_,
                   options_.frozen_after.count());
    }
    Frame f;
    f.image = std::move(image);
    f.captured_at = Clock::now();
    f.sequence = latest_ ? latest_->sequence + 1 : 1;
    latest_ = std::move(f);
    last_frame_steady_ = now_steady;
    health_.frames++;
    health_.last_frame_at = latest_->captured_at;
  }
  frame_cv_.notify_all();
}

void ThreadedFrameSource::Run() {
  std::mt19937 rng(options_.seed);
  int attempt = 0;
  bool ever_connected = false;
  while (!stop_) {
    try {
      Open();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        health_.connected = true;
        if (ever_connected) health_.reconnects++;
        last_frame_steady_ = std::chrono::steady_clock::now();  // stall clock restarts on open
        last_change_ = last_frame_steady_;
      }
      spdlog::info("[{}] {} {}", camera_id_, ever_connected ? "reconnected to" : "opened",
                   description_);
      ever_connected = true;
      std::string why;
      while (!stop_) {
        cv::Mat image;
        if (!Read(&image) || image.empty()) {
          why = "read failed or timed out";
          break;
        }
        attempt = 0;
        Publish(std::move(image));
        std::lock_guard<std::mutex> lock(mutex_);
        if (options_.reconnect_on_frozen && frozen_) {
          why = "stream frozen";
          break;
        }
      }
      Close();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        health_.connected = false;
        health_.last_error = why;
      }
    } catch (const std::exception& e) {
      try {
        Close();
      } catch (...) {
      }
      std::lock_guard<std::mutex> lock(mutex_);
      health_.connected = false;
      health_.last_error = e.what();
    }
    if (stop_) break;
    const auto delay = BackoffDelay(attempt++, options_.reconnect, rng);
    spdlog::warn("[{}] {}: {}; retry {} in {} ms", camera_id_, description_, Health().last_error,
                 attempt, delay.count());
    InterruptibleSleep(delay);
  }
}

}  // namespace icewatch::drivers
