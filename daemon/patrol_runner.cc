#include "daemon/patrol_runner.h"

#include <spdlog/spdlog.h>

#include "daemon/geojson.h"
#include "daemon/image_store.h"
#include "daemon/station_planner.h"

namespace icewatch::daemon {

std::vector<StationConfig> PatrolStations(const Config& config, const PatrolConfig& patrol) {
  if (patrol.generate_gsd_m) {
    return GenerateStations(config.site, config.cameras, *patrol.generate_gsd_m,
                            patrol.generate_max_stations);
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

  std::vector<StationObservations> observed;
  for (const auto& st : stations) {
    if (abort && abort->load()) break;
    // Both cameras move together; the station completes when the slower one has its frame.
    std::vector<std::future<StationCapture>> pending;
    StationObservations obs;
    obs.station = st.name;
    for (const auto& [cam, target] : st.targets) {
      auto it = workers.find(cam);
      if (it == workers.end()) continue;
      pending.push_back(it->second->Visit(st.name, target, patrol.speed, patrol.dwell_s, abort));
    }
    for (auto& f : pending) obs.captures.push_back(f.get());
    bool ok = !obs.captures.empty();
    std::string why;
    for (const auto& c : obs.captures) {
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
    metrics_->Add("icewatch_stations_total", {{"patrol", patrol.name}, {"result", ok ? "ok" : "failed"}});
    observed.push_back(std::move(obs));
  }
  const bool aborted = abort && abort->load();

  IceMeasurement m = measurer_->Measure(observed, config);
  MeasurementRecord rec;
  rec.time = Clock::now();
  rec.patrol = patrol.name;
  rec.patrol_run_id = out.run_id;
  rec.area_m2 = m.area_m2;
  rec.area_sigma_m2 = m.area_sigma_m2;
  rec.ice_fraction = m.ice_fraction;
  rec.reservoir_area_m2 = config.site.reservoir_area_m2;
  rec.coverage = m.coverage;
  rec.method = m.method;
  rec.stations_ok = out.stations_ok;
  rec.stations_total = static_cast<int>(stations.size());
  rec.quality = !m.area_m2 ? "failed" : (out.stations_failed > 0 || aborted ? "partial" : "ok");

  // Observations: one per camera per station, with the overlay written beside the database.
  std::vector<ObservationRecord> records;
  for (const auto& st : observed) {
    for (const auto& c : st.captures) {
      ObservationRecord o;
      o.camera_id = c.camera_id;
      o.station = st.station;
      o.status = c.ok() ? "ok" : c.status;
      o.time = c.frame ? c.frame->captured_at : Clock::now();
      o.reported = c.reported;
      nlohmann::json seg = {{"detail", c.detail}};
      for (const auto& s : m.stats) {
        if (s.camera_id != c.camera_id || s.station != st.station) continue;
        o.refined = s.refined;
        seg = s.segmentation;
        if (!s.overlay.empty()) {
          try {
            o.overlay_file = WriteOverlay(config.storage.image_dir, out.run_id, st.station,
                                          c.camera_id, o.time, s.overlay);
          } catch (const std::exception& e) {
            spdlog::error("[{}] {}", c.camera_id, e.what());
          }
        }
      }
      o.segmentation_json = seg.dump();
      records.push_back(o);
    }
  }

  out.status = aborted ? "aborted"
               : out.stations_ok == 0 ? "failed"
               : out.stations_failed > 0 ? "partial"
                                         : "ok";
  out.detail = m.note;
  if (!observed.empty()) {
    nlohmann::json props = {{"patrol", patrol.name}, {"method", m.method}, {"coverage", m.coverage},
                            {"time", FormatIso(rec.time)}};
    if (m.area_m2) props["area_m2"] = *m.area_m2;
    std::string geojson = BoundaryFeatureCollection(m.polygons, config.site, props).dump();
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
  out.duration_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
  spdlog::info("patrol {} (run {}): {} in {:.1f} s, {} ok / {} failed stations, area {}, coverage {:.2f}",
               patrol.name, out.run_id, out.status, out.duration_s, out.stations_ok,
               out.stations_failed, m.area_m2 ? std::to_string(*m.area_m2) + " m2" : "n/a",
               m.coverage);
  return out;
}

}  // namespace icewatch::daemon
