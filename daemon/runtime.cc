#include "daemon/runtime.h"

#include <malloc.h>
#include <unistd.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>

#include "daemon/calibration_mounts.h"
#include "daemon/camera_factory.h"
#include "daemon/image_store.h"
#include "daemon/reload.h"
#include "daemon/scheduler.h"
#include "daemon/signals.h"

namespace icewatch::daemon {

namespace {
constexpr auto kTick = std::chrono::milliseconds(100);
constexpr auto kPruneEvery = std::chrono::minutes(10);
constexpr auto kMemoryEvery = std::chrono::seconds(10);

// Resident set of this process (bytes), from /proc/self/statm; 0 where unreadable.
double ResidentBytes() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  if (!(in >> pages >> resident)) return 0.0;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

std::string ReadToken(const std::string& path) {
  if (path.empty()) return {};
  std::ifstream in(path);
  if (!in) throw std::runtime_error("api.token_file " + path + ": cannot read");
  std::string token;
  std::getline(in, token);
  while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
  if (token.size() < 16) {
    throw std::runtime_error("api.token_file " + path + ": token shorter than 16 characters");
  }
  return token;
}

// Aiming uses the calibrated mounts (the measurer reads the same file); logged once here.
Config WithCalibrationMounts(Config config) {
  for (const auto& p : ApplyCalibrationMounts(&config)) spdlog::warn("calibration: {}", p);
  for (const auto& c : config.cameras) {
    spdlog::info("[{}] aiming with pan-zero azimuth {:.3f} deg, tilt offset {:.3f} deg", c.id,
                 c.mapping.pan_zero_azimuth_deg, c.mapping.tilt_offset_deg);
  }
  return config;
}
}  // namespace

Runtime::Runtime(Config config, std::string config_path)
    : config_path_(std::move(config_path)),
      config_(std::make_shared<const Config>(WithCalibrationMounts(std::move(config)))) {
  const Config& cfg = *config_;
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(cfg.storage.database).parent_path(),
                                      ec);
  std::filesystem::create_directories(cfg.storage.image_dir, ec);
  store_ = std::make_unique<Store>(cfg.storage.database);
  spdlog::info("database {} (schema {}, {} measurements)", cfg.storage.database,
               store_->user_version(), store_->MeasurementCount());
  measurer_ = MakeStationMeasurer(cfg, store_.get());
  for (const auto& cam : cfg.cameras) {
    CameraIo io = MakeCameraIo(cam);
    if (!io.unavailable.empty()) spdlog::error("[{}] {}", cam.id, io.unavailable);
    auto w = std::make_unique<CameraWorker>(
        cam, std::move(io.ptz), std::move(io.frames), &metrics_,
        [this](const CameraEventRecord& e) {
          try {
            store_->InsertCameraEvent(e);
          } catch (const StoreError& err) {
            spdlog::error("[{}] event not stored: {}", e.camera_id, err.what());
          }
        },
        io.unavailable);
    if (io.frames_after_connect) w->SetFrameFactory(io.frames_after_connect);
    workers_.push_back(std::move(w));
  }
  runner_ = std::make_unique<PatrolRunner>(store_.get(), &metrics_, measurer_.get());
  api_ = std::make_unique<ApiService>(store_.get(), this, &metrics_);
  LoadToken(cfg);
  server_ = std::make_unique<RestServer>(api_.get(), &metrics_, cfg.api.web_dir);
}

Runtime::~Runtime() {
  stopping_ = true;
  if (patrol_thread_.joinable()) patrol_thread_.join();
  if (server_) server_->Stop();
  for (auto& w : workers_) w->Stop();
}

std::shared_ptr<const Config> Runtime::config() const {
  std::lock_guard lock(mutex_);
  return config_;
}

void Runtime::LoadToken(const Config& cfg) {
  try {
    api_->SetToken(ReadToken(cfg.api.token_file));
  } catch (const std::exception& e) {
    spdlog::error("{}: write endpoints disabled", e.what());
    api_->SetToken("");
  }
  if (cfg.api.token_file.empty()) spdlog::info("api: no token_file: write endpoints disabled");
}

void Runtime::RecomputeNextRuns() {
  auto cfg = config();
  const Clock::time_point now = Clock::now();
  std::map<std::string, std::optional<Clock::time_point>> next;
  for (const auto& p : cfg->patrols) {
    std::optional<Clock::time_point> last;
    try {
      if (auto r = store_->LastRun(p.name)) last = r->started;
    } catch (const StoreError& e) {
      spdlog::error("patrol {}: {}", p.name, e.what());
    }
    next[p.name] = NextRun(p.schedule, cfg->site, last, now);
  }
  std::lock_guard lock(mutex_);
  next_run_ = std::move(next);
}

std::vector<CameraView> Runtime::Cameras() {
  std::vector<CameraView> out;
  for (const auto& w : workers_) out.push_back(w->View());
  return out;
}

std::vector<PatrolView> Runtime::Patrols() {
  auto cfg = config();
  std::lock_guard lock(mutex_);
  std::vector<PatrolView> out;
  for (const auto& p : cfg->patrols) {
    PatrolView v;
    v.name = p.name;
    v.schedule = ScheduleJson(p.schedule);
    v.stations = p.generate_gsd_m ? -1 : static_cast<int>(p.stations.size());
    v.running = running_patrol_ == p.name;
    if (auto it = next_run_.find(p.name); it != next_run_.end()) v.next_run = it->second;
    out.push_back(v);
  }
  return out;
}

TriggerResult Runtime::TriggerPatrol(const std::string& name) {
  if (stopping_) return TriggerResult::kShuttingDown;
  auto cfg = config();
  if (!cfg->FindPatrol(name)) return TriggerResult::kUnknown;
  std::lock_guard lock(mutex_);
  if (!running_patrol_.empty() || !pending_.empty()) return TriggerResult::kBusy;
  pending_.emplace_back(name, "api");
  return TriggerResult::kStarted;
}

ForgetResult Runtime::ForgetLearnt() {
  ForgetResult r;
  // Held across the forget: no patrol starts meanwhile (StartNextPatrol takes the same lock).
  std::lock_guard lock(mutex_);
  if (!running_patrol_.empty() || !patrol_done_) {
    r.busy = true;
    return r;
  }
  const StationMeasurer::LearntCounts n = measurer_->ForgetLearnt();
  r.references = n.references;
  r.rolls = n.rolls;
  return r;
}

void Runtime::ScheduleTick() {
  const Clock::time_point now = Clock::now();
  std::lock_guard lock(mutex_);
  for (auto& [name, next] : next_run_) {
    if (!next || *next > now || running_patrol_ == name) continue;
    bool queued = false;
    for (const auto& [p, t] : pending_) queued = queued || p == name;
    if (!queued) pending_.emplace_back(name, "schedule");
    next.reset();  // recomputed when the run finishes
  }
}

void Runtime::StartNextPatrol() {
  if (!patrol_done_) return;
  if (patrol_thread_.joinable()) {
    patrol_thread_.join();
    {
      std::lock_guard lock(mutex_);
      running_patrol_.clear();
    }
    RecomputeNextRuns();
  }
  std::pair<std::string, std::string> job;
  {
    std::lock_guard lock(mutex_);
    if (pending_.empty()) return;
    job = pending_.front();
    pending_.pop_front();
    running_patrol_ = job.first;
  }
  auto cfg = config();
  const PatrolConfig* patrol = cfg->FindPatrol(job.first);
  if (!patrol) return;
  std::map<std::string, CameraWorker*> workers;
  for (const auto& w : workers_) workers[w->id()] = w.get();
  patrol_done_ = false;
  patrol_thread_ = std::thread([this, cfg, patrol, workers, trigger = job.second] {
    try {
      runner_->Run(*cfg, *patrol, workers, trigger, &stopping_);
    } catch (const std::exception& e) {
      spdlog::error("patrol {}: {}", patrol->name, e.what());
    }
    // The measurement's frames, rasters and per-thread buffers are freed by now; hand the heap
    // back to the system, which glibc keeps otherwise (an edge box idles between patrols).
    malloc_trim(0);
    patrol_done_ = true;
  });
}

void Runtime::Reload() {
  notifier_.Reloading();
  auto running = config();
  ReloadResult r = PrepareReload(*running, config_path_);
  if (!r.config) {
    metrics_.Add("icewatch_config_reloads_total", {{"result", "rejected"}});
    spdlog::error("reload: {} rejected, keeping the running config:", config_path_);
    for (const auto& e : r.errors) spdlog::error("reload:   {}", e);
    notifier_.ReloadDone("reload rejected; running the previous config");
    return;
  }
  for (const auto& k : r.kept)
    spdlog::warn("reload: {} changed: needs a restart, keeping the running value", k);
  spdlog::set_level(spdlog::level::from_str(r.config->log_level));
  LoadToken(*r.config);
  {
    std::lock_guard lock(mutex_);
    config_ = std::make_shared<const Config>(WithCalibrationMounts(std::move(*r.config)));
  }
  RecomputeNextRuns();
  metrics_.Add("icewatch_config_reloads_total", {{"result", "applied"}});
  spdlog::info("reload: {} applied", config_path_);
  notifier_.ReloadDone("config reloaded");
}

int Runtime::Run() {
  auto cfg = config();
  for (auto& w : workers_) w->Start();
  int port = 0;
  try {
    port = server_->Start(cfg->api.bind, cfg->api.port);
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    return 1;
  }
  RecomputeNextRuns();
  // The ready line: tests and operators wait for it; READY=1 follows the listening socket.
  spdlog::info("api listening on http://{}:{}", cfg->api.bind, port);
  notifier_.Ready("serving on " + cfg->api.bind + ":" + std::to_string(port));
  auto last_prune = std::chrono::steady_clock::now() - kPruneEvery;
  auto last_memory = std::chrono::steady_clock::now() - kMemoryEvery;
  double peak_resident = 0.0;
  while (!TerminateRequested()) {
    notifier_.WatchdogTick();
    if (TakeReloadRequest()) Reload();
    ScheduleTick();
    StartNextPatrol();
    if (std::chrono::steady_clock::now() - last_memory >= kMemoryEvery) {
      last_memory = std::chrono::steady_clock::now();
      const double resident = ResidentBytes();
      peak_resident = std::max(peak_resident, resident);
      metrics_.Set("icewatch_process_resident_bytes", {}, resident);
      metrics_.Set("icewatch_process_resident_peak_bytes", {}, peak_resident);
    }
    if (std::chrono::steady_clock::now() - last_prune >= kPruneEvery) {
      last_prune = std::chrono::steady_clock::now();
      auto c = config();
      auto pr = PruneImages(c->storage.image_dir, c->storage.retention, store_.get());
      if (pr.removed > 0) spdlog::info("images: retention removed {} files", pr.removed);
    }
    std::this_thread::sleep_for(kTick);
  }
  spdlog::info("stopping: aborting the current station, closing the database");
  notifier_.Stopping();
  stopping_ = true;
  if (patrol_thread_.joinable()) patrol_thread_.join();
  server_->Stop();
  for (auto& w : workers_) w->Stop();
  store_.reset();
  spdlog::info("stopped cleanly");
  return 0;
}

}  // namespace icewatch::daemon
