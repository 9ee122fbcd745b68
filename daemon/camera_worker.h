// One worker thread per camera: runs the patrol's station visits in order, and between them
// polls the camera's health, reconnecting with exponential backoff. Every log line names the
// camera.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <thread>

#include "daemon/api_service.h"
#include "daemon/config.h"
#include "daemon/metrics.h"
#include "daemon/station_measurer.h"
#include "daemon/store.h"
#include "drivers/frame_source.h"
#include "drivers/ptz_driver.h"

namespace icewatch::daemon {

using CameraEventSink = std::function<void(const CameraEventRecord&)>;

class CameraWorker {
 public:
  // ptz/frames may be null (driver not available): the camera then stays offline, saying why.
  CameraWorker(CameraConfig config, std::unique_ptr<drivers::PtzDriver> ptz,
               std::unique_ptr<drivers::FrameSource> frames, Metrics* metrics,
               CameraEventSink events, std::string unavailable_reason = {});
  ~CameraWorker();
  CameraWorker(const CameraWorker&) = delete;
  CameraWorker& operator=(const CameraWorker&) = delete;

  // For drivers whose stream is known only after Connect(): called once, after the first one.
  void SetFrameFactory(std::function<std::unique_ptr<drivers::FrameSource>(drivers::PtzDriver&)> f) {
    frame_factory_ = std::move(f);
  }
  // How long a stream keeps being decoded after the last station (default 10 s); before Start.
  void SetStreamIdleAfter(std::chrono::milliseconds d) { stream_idle_after_ = d; }
  void Start();
  void Stop();

  // Queues a visit: move, wait idle and steady, dwell, grab a frame newer than the steady
  // moment, read the pose back. abort (may be null) cuts waits short.
  std::future<StationCapture> Visit(const std::string& station, const StationTarget& target,
                                    double speed, double dwell_s,
                                    const std::atomic<bool>* abort);
  CameraView View() const;
  const std::string& id() const { return config_.id; }
  const CameraConfig& config() const { return config_; }

 private:
  void Loop();
  void PollHealth();
  StationCapture DoVisit(const std::string& station, const StationTarget& target, double speed,
                         double dwell_s, const std::atomic<bool>* abort);
  bool EnsureConnected();
  void RecordError(const std::string& operation, const std::exception& e);
  void RecordOnline(const drivers::PtzStatus& status);
  // Sleeps up to d; false if stopping or aborted.
  bool Sleep(std::chrono::milliseconds d, const std::atomic<bool>* abort);

  CameraConfig config_;
  std::unique_ptr<drivers::PtzDriver> ptz_;
  std::unique_ptr<drivers::FrameSource> frames_;
  std::function<std::unique_ptr<drivers::FrameSource>(drivers::PtzDriver&)> frame_factory_;
  Metrics* metrics_;
  CameraEventSink events_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  std::thread thread_;

  CameraView view_;  // guarded by mutex_
  bool connected_ = false;  // worker thread only
  // Streams are decoded only around patrols (decoding a 1080p stream all winter costs a few
  // percent of a core each): paused after stream_idle_after_ without a station (checked at the
  // health polls), resumed at the next visit while the head moves. Worker thread only (and Start before the thread runs).
  std::chrono::milliseconds stream_idle_after_ = std::chrono::seconds(10);
  bool streaming_ = false;
  bool stream_restarted_ = false;  // resumed in the current visit: its first frame may take long
  std::chrono::steady_clock::time_point last_visit_{};
  std::chrono::steady_clock::time_point next_poll_{};
  double backoff_s_ = 0.0;
};

}  // namespace icewatch::daemon
