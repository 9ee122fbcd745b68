// The running daemon: camera workers, the schedule, one patrol at a time on its own thread,
// the REST server, reload and shutdown. main.cc builds one and calls Run().
#pragma once

#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "daemon/api_service.h"
#include "daemon/camera_worker.h"
#include "daemon/config.h"
#include "daemon/metrics.h"
#include "daemon/notify.h"
#include "daemon/patrol_runner.h"
#include "daemon/rest_server.h"
#include "daemon/station_measurer.h"
#include "daemon/store.h"

namespace icewatch::daemon {

class Runtime : public RuntimeView {
 public:
  // Opens the store and builds the workers; throws StoreError / std::runtime_error.
  Runtime(Config config, std::string config_path);
  ~Runtime() override;

  // Serves until SIGTERM/SIGINT; returns the exit code (0 on a clean stop).
  int Run();

  std::vector<CameraView> Cameras() override;
  std::vector<PatrolView> Patrols() override;
  TriggerResult TriggerPatrol(const std::string& name) override;
  ForgetResult ForgetLearnt() override;

 private:
  std::shared_ptr<const Config> config() const;
  void Reload();
  void ScheduleTick();
  void StartNextPatrol();
  void RecomputeNextRuns();
  void LoadToken(const Config& config);

  std::string config_path_;
  mutable std::mutex mutex_;
  std::shared_ptr<const Config> config_;
  Metrics metrics_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<StationMeasurer> measurer_;
  std::vector<std::unique_ptr<CameraWorker>> workers_;
  std::unique_ptr<PatrolRunner> runner_;
  std::unique_ptr<ApiService> api_;
  std::unique_ptr<RestServer> server_;
  Notifier notifier_;

  std::map<std::string, std::optional<Clock::time_point>> next_run_;  // guarded by mutex_
  std::deque<std::pair<std::string, std::string>> pending_;         // (patrol, trigger)
  std::string running_patrol_;                                      // "" when idle
  std::thread patrol_thread_;
  std::atomic<bool> patrol_done_{true};
  std::atomic<bool> stopping_{false};
};

}  // namespace icewatch::daemon
