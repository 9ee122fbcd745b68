#include "daemon/patrol_runner.h"

#include <spdlog/spdlog.h>

#include <condition_variable>
#include <future>
#include <mutex>

#include "daemon/geojson.h"
#include "daemon/image_store.h"
#include "daemon/station_planner.h"

namespace icewatch::daemon {

namespace {

// Stations whose frames may wait for their measurement (the one being measured included) before
// the cameras move on: 2 keeps the measurement of station k overlapping the move to k+1.
constexpr int kMaxQueuedStations = 2;

// Runs the station through the patrol's measurement and writes its overlays (measuring thread).
std::vector<MeasuredCapture> MeasureStation(PatrolMeasurement* measuring,
                                            const StationObservations& obs,
                                            const std::string& image_dir, std::int64_t run_id) {
  std::vector<MeasuredCapture> out;
  std::vector<CameraObservationStats> stats;
  try {
    stats = measuring->AddStation(obs);
  } catch (const std::exception& e) {
    spdlog::error("station {}: measurement failed: {}", obs.station, e.what());
    return out;
  }
  for (auto& s : stats) {
    MeasuredCapture mc;
    if (!s.overlay.empty()) {
      Clock::time_point t = Clock::now();
      for (const auto& c : obs.captures) {
        if (c.camera_id == s.camera_id && c.frame) t = c.frame->captured_at;
      }
      try {
        mc.overlay_file = WriteOverlay(image_dir, run_id, obs.station, s.camera_id, t, s.overlay);
      } catch (const std::exception& e) {
        spdlog::error("[{}] {}", s.camera_id, e.what());
      }
      s.overlay = cv::Mat();
    }
    mc.stats = std::move(s);
    out.push_back(std::move(mc));
  }
  return out;
}

}  // namespace

MeasurementRecord MeasurementRecordOf(const IceMeasurement& m, const Config& config,
                                      const std::string& patrol, std::int64_t run_id,
                                      Clock::time_point time) {
  MeasurementRecord rec;
  rec.time = time;
  rec.patrol = patrol;
  rec.patrol_run_id = run_id;
  rec.area_m2 = m.area_m2;
  rec.area_sigma_m2 = m.area_sigma_m2;
  rec.ice_fraction = m.ice_fraction;
  rec.reservoir_area_m2 = config.site.reservoir_area_m2;
  rec.coverage = m.coverage;
  rec.observed_ice_m2 = m.observed_ice_m2;
  rec.unobserved_area_m2 = m.unobserved_area_m2;
  rec.estimated_ice_m2 = m.estimated_ice_m2;
  rec.estimated_ice_sigma_m2 = m.estimated_ice_sigma_m2;
  rec.method = m.method;
  rec.open_water_declaration_id = m.open_water_declaration_id;
  rec.open_water_patrol = m.open_water_patrol;
  rec.quality = m.area_m2 ? "ok" : "failed";
  return rec;
}

std::string MeasurementGeoJson(const IceMeasurement& m, const Config& config,
                               const std::string& patrol, Clock::time_point time) {
  nlohmann::json props = {{"patrol", patrol},
                          {"method", m.method},
                          {"coverage", m.coverage},
                          {"time", FormatIso(time)}};
  if (m.area_m2) props["area_m2"] = *m.area_m2;
  if (m.area_sigma_m2) props["area_sigma_m2"] = *m.area_sigma_m2;
  if (m.observed_ice_m2) props["observed_ice_m2"] = *m.observed_ice_m2;
  if (m.unobserved_area_m2) props["unobserved_area_m2"] = *m.unobserved_area_m2;
  if (m.estimated_ice_m2) props["estimated_ice_m2"] = *m.estimated_ice_m2;
  if (m.estimated_ice_sigma_m2) props["estimated_ice_sigma_m2"] = *m.estimated_ice_sigma_m2;
  if (m.open_water_declaration_id) {
    props["open_water_declaration"] = {{"id", *m.open_water_declaration_id},
                                       {"patrol", m.open_water_patrol}};
  }
  if (!m.uncertainty.empty()) props["uncertainty"] = m.uncertainty;
  return BoundaryFeatureCollection(m.polygons, config.site, props).dump();
}

std::vector<StationConfig> PatrolStations(const Config& config, const PatrolConfig& patrol) {
  if (patrol.generate_gsd_m) {
    return GenerateStations(config.site, config.cameras, *patrol.generate_gsd_m,
                            patrol.generate_max_stations, patrol.generate_shore_gsd_m.value_or(0.0),
                            patrol.generate_max_shore_stations);
  }
  return patrol.stations;
}

PatrolOutcome PatrolRunner::Run(const Config& config, const PatrolConfig& patrol,
                                const std::map<std::string, CameraWorker*>& workers,
                                const std::string& trigger, const std::atomic<bool>* abort) {
  const auto t0 = std::chrono::steady_clock::now();
  PatrolOutcome out;
  const Clock::time_point started = Clock::now();
  out.run_id = store_->BeginPatrolRun(patrol.name, trigger, started);

  std::map<std::string, drivers::PtzPosition> at;
  for (const auto& [id, w] : workers) {
    if (auto p = w->View().position) at[id] = *p;
  }
  std::vector<StationConfig> stations = OrderStations(PatrolStations(config, patrol), at);
  spdlog::info("patrol {} (run {}, {}): {} stations", patrol.name, out.run_id, trigger,
               stations.size());

  // Station k is measured (and its overlays written) on a measuring thread while the cameras
  // move on to station k+1; each job waits for the previous one, so stations arrive in order.
  std::unique_ptr<PatrolMeasurement> measuring = measurer_->Begin(config);
  std::vector<std::vector<MeasuredCapture>> measured(stations.size());
  std::future<void> previous;
  std::vector<StationObservations> observed;  // statuses and frame times, pixels dropped
  // Stations captured but not yet measured hold their frames (two 1080p BGR frames, 12 MB): when
  // the measurement falls behind the cameras (a busy box, a long shore pass), the cameras wait
  // before the next move instead of piling frames up.
  std::mutex queue_mutex;
  std::condition_variable queue_cv;
  int queued = 0;
  for (size_t k = 0; k < stations.size(); ++k) {
    const auto& st = stations[k];
    if (abort && abort->load()) break;
    {
      std::unique_lock lock(queue_mutex);
      queue_cv.wait(lock, [&] { return queued < kMaxQueuedStations || (abort && abort->load()); });
    }
    // Both cameras move together; the station completes when the slower one has its frame.
    std::vector<std::future<StationCapture>> pending;
    auto obs = std::make_shared<StationObservations>();
    obs->station = st.name;
    for (const auto& [cam, target] : st.targets) {
      auto it = workers.find(cam);
      if (it == workers.end()) continue;
      pending.push_back(it->second->Visit(st.name, target, patrol.speed, patrol.dwell_s, abort));
    }
    for (auto& f : pending) obs->captures.push_back(f.get());
    bool ok = !obs->captures.empty();
    std::string why;
    for (const auto& c : obs->captures) {
      if (!c.ok()) {
        ok = false;
        why += (why.empty() ? "" : ", ") + c.camera_id + " " + c.status;
      }
    }
    if (ok) {
      out.stations_ok++;
    } else {
      out.stations_failed++;
      spdlog::warn("patrol {}: station {} failed ({}); going on", patrol.name, st.name, why);
    }
    metrics_->Add("icewatch_stations_total",
                  {{"patrol", patrol.name}, {"result", ok ? "ok" : "failed"}});
    StationObservations light = *obs;
    for (auto& c : light.captures) {
      if (c.frame) c.frame->image = cv::Mat();
    }
    observed.push_back(std::move(light));
    {
      std::lock_guard lock(queue_mutex);
      ++queued;
    }
    previous = std::async(std::launch::async, [&, k, obs, prev = std::move(previous)]() mutable {
      if (prev.valid()) prev.get();
      // Stopping: a station still queued is not measured (SIGTERM must exit in seconds).
      if (!(abort && abort->load())) {
        measured[k] = MeasureStation(measuring.get(), *obs, config.storage.image_dir, out.run_id);
      }
      obs.reset();  // its frames go now, not when the chain of jobs ends
      {
        std::lock_guard lock(queue_mutex);
        --queued;
      }
      queue_cv.notify_all();
    });
  }
  const auto t_captured = std::chrono::steady_clock::now();
  if (previous.valid()) previous.get();
  const bool aborted = abort && abort->load();
  const auto t_stations = std::chrono::steady_clock::now();

  IceMeasurement m = measuring->Finish();
  const auto t_measured = std::chrono::steady_clock::now();
  MeasurementRecord rec = MeasurementRecordOf(m, config, patrol.name, out.run_id, Clock::now());
  rec.stations_ok = out.stations_ok;
  rec.stations_total = static_cast<int>(stations.size());
  if (rec.quality == "ok" && (out.stations_failed > 0 || aborted)) rec.quality = "partial";

  // Observations: one per camera per station, with the overlay already beside the database.
  std::vector<ObservationRecord> records;
  for (size_t k = 0; k < observed.size(); ++k) {
    const auto& st = observed[k];
    for (const auto& c : st.captures) {
      ObservationRecord o;
      o.camera_id = c.camera_id;
      o.station = st.station;
      o.status = c.ok() ? "ok" : c.status;
      o.time = c.frame ? c.frame->captured_at : Clock::now();
      o.reported = c.reported;
      nlohmann::json seg = {{"detail", c.detail}};
      for (const auto& mc : measured[k]) {
        if (mc.stats.camera_id != c.camera_id) continue;
        o.refined = mc.stats.refined;
        seg = mc.stats.segmentation;
        o.overlay_file = mc.overlay_file;
      }
      o.segmentation_json = seg.dump();
      records.push_back(o);
    }
  }

  out.status = aborted                   ? "aborted"
               : out.stations_ok == 0    ? "failed"
               : out.stations_failed > 0 ? "partial"
                                         : "ok";
  out.detail = m.note;
  if (!observed.empty()) {
    const std::string geojson = MeasurementGeoJson(m, config, patrol.name, rec.time);
    try {
      out.measurement_id = store_->InsertMeasurement(rec, geojson, records);
      metrics_->Add("icewatch_measurements_total", {});
      if (m.area_m2) metrics_->Set("icewatch_last_area_m2", {}, *m.area_m2);
      metrics_->Set("icewatch_last_coverage_ratio", {}, m.coverage);
    } catch (const StoreError& e) {
      metrics_->Add("icewatch_store_errors_total", {{"kind", e.disk_full() ? "full" : "other"}});
      spdlog::error("patrol {}: measurement not stored: {}", patrol.name, e.what());
      out.status = "failed";
      out.detail = e.what();
    }
  }
  const auto t_end = std::chrono::steady_clock::now();
  out.duration_s = std::chrono::duration<double>(t_end - t0).count();
  auto ms = [](std::chrono::steady_clock::duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
  };
  spdlog::debug(
      "patrol {} (run {}) timeline: stations {:.0f} ms, then the last station's "
      "measurement {:.0f} ms, merge {:.0f} ms, store {:.0f} ms",
      patrol.name, out.run_id, ms(t_captured - t0), ms(t_stations - t_captured),
      ms(t_measured - t_stations), ms(t_end - t_measured));
  PatrolRunRecord run;
  run.id = out.run_id;
  run.finished = Clock::now();
  run.status = out.status;
  run.stations_ok = out.stations_ok;
  run.stations_failed = out.stations_failed;
  run.duration_s = out.duration_s;
  run.detail = out.detail;
  try {
    store_->FinishPatrolRun(run);
  } catch (const StoreError& e) {
    spdlog::error("patrol {}: run not recorded: {}", patrol.name, e.what());
  }
  metrics_->Add("icewatch_patrol_runs_total", {{"patrol", patrol.name}, {"status", out.status}});
  metrics_->Add("icewatch_patrol_duration_seconds_sum", {{"patrol", patrol.name}}, out.duration_s);
  metrics_->Add("icewatch_patrol_duration_seconds_count", {{"patrol", patrol.name}});
  metrics_->Set("icewatch_patrol_last_duration_seconds", {{"patrol", patrol.name}}, out.duration_s);
  spdlog::info(
      "patrol {} (run {}): {} in {:.1f} s, {} ok / {} failed stations, area {}, coverage {:.3f}",
      patrol.name, out.run_id, out.status, out.duration_s, out.stations_ok, out.stations_failed,
      m.area_m2 ? fmt::format("{:.0f} m2 (sigma {:.0f}; observed {:.0f}, estimated {:.0f} in "
                              "{:.0f} m2 unobserved)",
                              *m.area_m2, m.area_sigma_m2.value_or(0.0),
                              m.observed_ice_m2.value_or(*m.area_m2),
                              m.estimated_ice_m2.value_or(0.0), m.unobserved_area_m2.value_or(0.0))
                : "n/a",
      m.coverage);
  return out;
}

}  // namespace icewatch::daemon
