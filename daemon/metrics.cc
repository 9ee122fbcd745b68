#include "daemon/metrics.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace icewatch::daemon {

Metrics::Metrics() {
  // Every family the daemon exports, declared once.
  const std::vector<std::tuple<const char*, const char*, const char*>> declared = {
      {"icewatch_patrol_runs_total", "counter", "Patrol runs finished, by patrol and status."},
      {"icewatch_patrol_duration_seconds_sum", "counter", "Total patrol run time, by patrol."},
      {"icewatch_patrol_duration_seconds_count", "counter", "Patrol runs timed, by patrol."},
      {"icewatch_patrol_last_duration_seconds", "gauge", "Duration of the last patrol run."},
      {"icewatch_stations_total", "counter", "Stations visited, by patrol and result."},
      {"icewatch_measurements_total", "counter", "Measurements stored."},
      {"icewatch_last_area_m2", "gauge", "Ice area of the latest measurement (m2)."},
      {"icewatch_last_coverage_ratio", "gauge", "Reservoir share observed by the latest measurement."},
      {"icewatch_camera_up", "gauge", "1 if the camera answers, 0 if not."},
      {"icewatch_camera_reconnects_total", "counter", "Camera reconnects, by camera."},
      {"icewatch_camera_errors_total", "counter", "Camera operation errors, by camera and kind."},
      {"icewatch_store_errors_total", "counter", "Database write failures, by kind."},
      {"icewatch_http_requests_total", "counter", "REST requests, by status code."},
      {"icewatch_config_reloads_total", "counter", "SIGHUP reloads, by result."},
      {"icewatch_process_resident_bytes", "gauge",
       "Resident memory of the daemon (bytes), sampled every 10 s."},
      {"icewatch_process_resident_peak_bytes", "gauge",
       "Highest resident memory sampled since the start (bytes)."},
  };
  for (const auto& [name, type, help] : declared) families_[name] = Family{help, type, {}};
}

std::string Metrics::RenderLabels(const Labels& labels) {
  if (labels.empty()) return {};
  std::string out = "{";
  for (size_t i = 0; i < labels.size(); ++i) {
    if (i) out += ",";
    out += labels[i].first + "=\"";
    for (char c : labels[i].second) {
      if (c == '\\' || c == '"') out += '\\';
      if (c == '\n') {
        out += "\\n";
        continue;
      }
      out += c;
    }
    out += "\"";
  }
  return out + "}";
}

Metrics::Family& Metrics::FamilyOrDie(const std::string& name) {
  auto it = families_.find(name);
  if (it == families_.end()) throw std::logic_error("metrics: undeclared family " + name);
  return it->second;
}

void Metrics::Add(const std::string& name, const Labels& labels, double delta) {
  std::lock_guard lock(mutex_);
  FamilyOrDie(name).series[RenderLabels(labels)] += delta;
}

void Metrics::Set(const std::string& name, const Labels& labels, double value) {
  std::lock_guard lock(mutex_);
  FamilyOrDie(name).series[RenderLabels(labels)] = value;
}

double Metrics::Get(const std::string& name, const Labels& labels) const {
  std::lock_guard lock(mutex_);
  auto it = families_.find(name);
  if (it == families_.end()) return 0.0;
  auto s = it->second.series.find(RenderLabels(labels));
  return s == it->second.series.end() ? 0.0 : s->second;
}

std::string Metrics::Render() const {
  std::lock_guard lock(mutex_);
  std::string out;
  char buf[64];
  for (const auto& [name, f] : families_) {
    out += "# HELP " + name + " " + f.help + "\n# TYPE " + name + " " + f.type + "\n";
    for (const auto& [labels, value] : f.series) {
      if (std::isnan(value)) {
        std::snprintf(buf, sizeof buf, "NaN");
      } else {
        std::snprintf(buf, sizeof buf, "%.17g", value);
      }
      out += name + labels + " " + buf + "\n";
    }
  }
  return out;
}

}  // namespace icewatch::daemon
