// A random simulated site (issue 19): an icewatch-scenario/1 document with a shoreline, two PTZ
// cameras, GCP targets, landmarks, a winter of ice epochs and, optionally, the imperfections of a
// real survey as truth fields (docs/site-generator.md). Independent of measure/ (DESIGN.md 6):
// the truth areas come from an exact polygon clip written here.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/scenario.h"

namespace icewatch::sim {

struct SiteGeneratorOptions {
  // The shoreline's extent (largest distance between two of its vertices), m; drawn uniformly
  // in [min_across_m, max_across_m]; 50 <= min <= max <= 2000.
  double min_across_m = 150.0;
  double max_across_m = 600.0;
  // Write the truth fields of an imperfect survey: the true waterline 0.2-0.5 m off the surveyed
  // shoreline, a water level per epoch within +-0.5 m of surface_up_m with the gauge reading,
  // GCP RTK error (2 cm), the lens k1 off its datasheet by up to 0.02. false: a perfect survey
  // (none of those fields are written).
  bool survey_imperfections = true;
  void Check() const;  // throws std::invalid_argument naming the bad field
};

// The site for seed: the same JSON for the same seed and options (the generator's random
// numbers come from std::mt19937_64, whose output the standard fixes). Always valid for
// LoadScenario; "generator" holds the draw's summary (layout, extent, epoch kinds), which the
// loader ignores. Throws std::invalid_argument for bad options.
nlohmann::json GenerateSite(unsigned seed, const SiteGeneratorOptions& options = {});

// Area (m2) of polygons (exteriors CCW, holes CW, polygons not overlapping one another) inside
// the CCW ring clip, integrated over the boundary of the intersection (Green's theorem: the
// polygons' edges inside clip plus clip's edges inside the polygons). Exact up to rounding for
// simple rings in general position.
double ClippedArea(const std::vector<Polygon>& polygons, const Ring& clip);

// Signed area of a ring (positive: CCW).
double SignedArea(const Ring& ring);

}  // namespace icewatch::sim
