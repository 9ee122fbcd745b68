// The accuracy benchmark over generated sites (issue 19): for seeds first_seed ..
// first_seed + sites - 1, a site from sim::GenerateSite (in memory), its cameras commissioned by
// the sweep survey (bench/sim_calibration.h, the code `icewatch commission` runs) and every ice
// epoch measured end to end (bench::RunAccuracy), all with one simulation seed (the cameras'
// noise and the renderer's, AccuracyOptions.seed, the same for every site). Per site: the
// geometry, the commissioning against the targets (residual RMS within
// residual_factor x the site's pointing noise, solved offsets within max_z standard errors of
// the truth fields), the area errors and the median edge RMSE against the PTZ-only limit; then
// a summary over the sites. A site that fails (commissioning or later) is reported with its
// reason and the run goes on.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/accuracy.h"
#include "sim/site_generator.h"

namespace icewatch::bench {

struct SitesOptions {
  unsigned first_seed = 1;  // generator seed of the first site
  int sites = 1;            // how many consecutive seeds; 1..1000
  int jobs = 1;             // sites run at once, one thread each; 1..64
  sim::SiteGeneratorOptions generator;
  // The benchmark run on every site; accuracy.seed is the simulation seed of every site.
  // verbose and the diagnostics are not allowed (parallel sites would interleave them).
  AccuracyOptions accuracy;
  // Targets (issue 19). Commissioning: per camera, the per-axis RMS of the calibration's
  // residuals as angles (residual_m / range_m) at most residual_factor x the pointing noise of
  // one frame (repeatability, backlash / 2, wind jitter / sqrt 2 combined: the figure the
  // PTZ-only limit uses), and every solved pan zero, tilt offset, roll and focal scale within
  // max_z standard errors of its truth field.
  double residual_factor = 1.5;    // > 0
  double max_z = 3.0;              // > 0
  double area_target_pct = 0.3;    // per epoch, % of the reservoir; > 0
  double edge_share_target = 0.9;  // share of sites with median edge RMSE <= PTZ limit; 0..1
  void Check() const;              // throws std::invalid_argument naming the field
};

// One solved parameter against its truth.
struct ParameterCheck {
  std::string name;  // pan_zero_azimuth_deg, tilt_offset_deg, roll_deg, focal_scale@zoom=...
  double solved = 0.0;
  double truth = 0.0;
  double std_error = 0.0;
  double z = 0.0;  // |solved - truth| / std_error (pan zero: the angle difference); inf if se 0
  bool ok = false;
};

struct CameraCommissioning {
  std::string id;
  double pointing_noise_deg = 0.0;  // per axis, one frame (scorer, from the truth fields)
  double residual_rms_deg = 0.0;    // per axis, of the calibration's residuals
  double residual_rms_px = 0.0;
  int observations = 0;
  int frames = 0;
  bool residual_ok = false;
  std::vector<ParameterCheck> parameters;
  bool offsets_ok = false;
};

struct SiteGeometry {
  double across_m = 0.0;
  double reservoir_area_m2 = 0.0;
  bool convex = false;
  std::string layout;  // "one shore" or "opposite shores"
  double baseline_m = 0.0;
  std::vector<std::string> camera_ids;
  std::vector<double> heights_m;     // above surface_up_m
  std::vector<double> pan_zero_deg;  // truth
  int gcps = 0;
  std::vector<std::string> epochs;  // kind (surface)
};

enum class SiteStatus {
  kMeasured,             // commissioned and every epoch measured
  kCommissioningFailed,  // the survey stopped (measure::GcpSurveyError)
  kFailed,               // the site could not be generated or loaded, or the run threw
};
const char* SiteStatusName(SiteStatus status);

struct SiteResult {
  unsigned seed = 0;
  SiteStatus status = SiteStatus::kFailed;
  std::string failure;  // the reason, when not measured
  SiteGeometry geometry;
  std::vector<CameraCommissioning> cameras;
  bool commissioning_ok = false;  // every camera's residual and offsets within the targets
  std::vector<FrameScore> frames;
  double reservoir_area_m2 = 0.0;
  double max_area_error_pct = 0.0;  // worst epoch, % of the reservoir
  // Medians over the epochs that have a scored ice edge (edge_samples > 0); edge_scored false
  // when no epoch has one.
  bool edge_scored = false;
  double median_edge_rmse_m = 0.0;
  double median_edge_ptz_limit_m = 0.0;
  bool edge_ok = false;  // edge_scored and median RMSE <= median PTZ limit
  int stations = 0;
  double seconds = 0.0;  // wall time of the site
};

struct SitesSummary {
  int sites = 0;
  int measured = 0;
  int commissioned = 0;               // the survey solved and the site was measured (kMeasured)
  int commissioning_on_target = 0;    // solved and within the residual and offset targets
  int epochs = 0;                     // measured epochs over the measured sites
  int epochs_area_ok = 0;             // of those, area error <= area_target_pct
  double worst_area_error_pct = 0.0;  // over every measured epoch
  unsigned worst_area_seed = 0;
  double median_area_error_pct = 0.0;  // median over every measured epoch
  int edge_sites = 0;                  // measured sites with a scored edge
  int edge_ok_sites = 0;               // of those, median edge RMSE <= the PTZ limit
  // edge_ok_sites / (sites - measured sites without a scored edge): a failed site counts as
  // not meeting the edge target.
  double edge_ok_share = 0.0;
  double commissioned_share = 0.0;  // commissioned / sites
  double commissioning_on_target_share = 0.0;
  bool area_target_met = false;           // every epoch of every site, and no site failed
  bool edge_target_met = false;           // edge_ok_share >= edge_share_target
  bool commissioning_target_met = false;  // every site commissioned within the targets
};

// The site document for a seed (tests may make one unsolvable). Default: sim::GenerateSite.
using SiteSource = std::function<nlohmann::json(unsigned seed)>;

// The commissioning of one site's cameras against the scenario's truth fields.
std::vector<CameraCommissioning> CheckCommissioning(
    const sim::Scenario& scenario, const std::vector<SimCameraCalibration>& calibrations,
    const SitesOptions& options);

// Fills a SiteResult's per-site figures (max area, medians, edge_ok) from its frames.
void ScoreSite(SiteResult* site);

// One site, end to end. Never throws for a site's failure (status and failure say it).
SiteResult RunSite(unsigned seed, const SitesOptions& options, const SiteSource& source = {});

// Every site, options.jobs at a time; on_done (may be empty) is called once per finished site,
// from the worker thread, serialised. Results in seed order.
std::vector<SiteResult> RunSites(const SitesOptions& options, const SiteSource& source = {},
                                 const std::function<void(const SiteResult&)>& on_done = {});

SitesSummary SummarizeSites(const std::vector<SiteResult>& sites, const SitesOptions& options);

std::string SiteTable(const SiteResult& site, const SitesOptions& options);
std::string SitesSummaryTable(const std::vector<SiteResult>& sites, const SitesOptions& options);
// {"first_seed", "sites", "simulation_seed", "method", "targets", "results": [...],
//  "summary": {...}}
nlohmann::json SitesJson(const std::vector<SiteResult>& sites, const SitesOptions& options);

}  // namespace icewatch::bench
