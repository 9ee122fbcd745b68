// Prometheus text exposition (version 0.0.4) of the daemon's counters and gauges.
#pragma once

#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace icewatch::daemon {

class Metrics {
 public:
  using Labels = std::vector<std::pair<std::string, std::string>>;
  Metrics();

  void Add(const std::string& name, const Labels& labels, double delta = 1.0);
  void Set(const std::string& name, const Labels& labels, double value);
  double Get(const std::string& name, const Labels& labels) const;
  std::string Render() const;

 private:
  struct Family {
    std::string help;
    std::string type;  // "counter" | "gauge"
    std::map<std::string, double> series;  // rendered label set -> value
  };
  static std::string RenderLabels(const Labels& labels);
  Family& FamilyOrDie(const std::string& name);

  mutable std::mutex mutex_;
  std::map<std::string, Family> families_;
};

}  // namespace icewatch::daemon
