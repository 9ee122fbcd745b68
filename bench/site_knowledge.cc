#include "bench/site_knowledge.h"

namespace icewatch::bench {

namespace {
measure::Curve ToCurve(const sim::Curve& c) { return measure::Curve(c.begin(), c.end()); }
}  // namespace

SiteKnowledge SiteKnowledgeFromScenario(const sim::Scenario& scenario) {
  SiteKnowledge site;
  site.name = scenario.name;
  site.origin = {scenario.origin.lat_deg, scenario.origin.lon_deg, scenario.origin.h_m};
  site.surface_up_m = scenario.surface_up_m;
  site.shoreline.assign(scenario.reservoir.begin(), scenario.reservoir.end());
  site.reservoir_area_m2 = std::abs(measure::SignedRingArea(site.shoreline));
  for (const auto& c : scenario.cameras) {
    SiteCamera cam;
    cam.id = c.id;
    cam.center_in_enu = c.enu;
    cam.lens.width = c.sensor.width;
    cam.lens.height = c.sensor.height;
    cam.lens.pixel_um = c.sensor.pixel_um;
    cam.lens.zoom_curve_mm = ToCurve(c.lens.zoom_curve_mm);
    cam.lens.k1 = ToCurve(c.lens.k1);
    cam.lens.k2 = ToCurve(c.lens.k2);
    cam.tilt_min_deg = c.ptz.tilt_min_deg;
    cam.tilt_max_deg = c.ptz.tilt_max_deg;
    site.cameras.push_back(cam);
  }
  for (std::size_t i = 0; i < scenario.gcps.size(); ++i) {
    site.gcps.push_back({scenario.gcps[i].id, static_cast<int>(i), scenario.gcps[i].enu});
  }
  for (const auto& e : scenario.ice) site.gauge_up_m.push_back(scenario.GaugeUp(&e));
  return site;
}

}  // namespace icewatch::bench
