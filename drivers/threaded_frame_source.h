// The reader-thread machinery shared by the RTSP and snapshot frame sources: newest frame with
// time and sequence, FrameAfter, stall and frozen detection, reconnect with backoff + jitter.
// A subclass only opens, reads one frame and closes.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include "drivers/frame_source.h"

namespace icewatch::drivers {

struct ReconnectOptions {
  std::chrono::milliseconds initial_backoff{500};
  std::chrono::milliseconds max_backoff{10000};
  double jitter = 0.2;  // +-20 % of each delay, so two cameras do not retry in lockstep
  void Check() const;
};

// Delay before reconnect attempt `attempt` (0 = first retry): initial * 2^attempt, capped,
// then scaled by a uniform factor in [1 - jitter, 1 + jitter].
std::chrono::milliseconds BackoffDelay(int attempt, const ReconnectOptions& options,
                                       std::mt19937& rng);

struct FrameWatchOptions {
  std::chrono::milliseconds stall_after{5000};    // no new frame this long -> stalled, reconnect
  std::chrono::milliseconds frozen_after{10000};  // identical frames this long -> frozen; 0 = off
  bool reconnect_on_frozen = true;
  double frozen_threshold = 0.5;  // mean abs difference (grey levels, 64x36 thumbnail) = "same"
  ReconnectOptions reconnect;
  std::uint32_t seed = 1;  // jitter RNG
  void Check() const;
};

class ThreadedFrameSource : public FrameSource {
 public:
  ThreadedFrameSource(std::string camera_id, std::string description, FrameWatchOptions options);
  ~ThreadedFrameSource() override;

  const std::string& camera_id() const override { return camera_id_; }
  void Start() override;
  void Stop() override;
  std::optional<Frame> Latest() const override;
  std::optional<Frame> FrameAfter(Clock::time_point t, std::chrono::milliseconds timeout) override;
  FrameSourceHealth Health() const override;

 protected:
  // Called on the reader thread. Open/Read throw std::exception (or return false from Read) on
  // failure; the base logs, closes, backs off and reopens. Read must return within a bounded time.
  virtual void Open() = 0;
  virtual bool Read(cv::Mat* bgr) = 0;
  virtual void Close() = 0;
  bool stopping() const { return stop_.load(); }
  // Sleeps up to d, returning early on Stop().
  void InterruptibleSleep(std::chrono::milliseconds d);

 private:
  void Run();
  void Publish(cv::Mat image);

  std::string camera_id_;
  std::string description_;  // for logs: the URL without credentials
  FrameWatchOptions options_;
  std::thread thread_;
  std::atomic<bool> stop_{false};

  mutable std::mutex mutex_;
  std::condition_variable frame_cv_;
  std::condition_variable stop_cv_;
  std::optional<Frame> latest_;
  cv::Mat thumbnail_;
  std::chrono::steady_clock::time_point last_change_{};
  std::chrono::steady_clock::time_point last_frame_steady_{};
  std::chrono::steady_clock::time_point started_{};
  FrameSourceHealth health_;
  bool frozen_ = false;
};

// "rtsp://user:pw@host/x" -> "rtsp://host/x" for logs.
std::string RedactUrl(const std::string& url);

}  // namespace icewatch::drivers
