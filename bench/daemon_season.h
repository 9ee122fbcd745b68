// The daemon's season benchmark (issue 20): icewatchd against icewatch-camsim over ONVIF + RTSP,
// one patrol per ice epoch of a scenario, the served area scored against the scenario's truth.
// Shared by `icewatch bench daemon` (tools/icewatch/cmd_bench_daemon.cc) and
// `daemon_bench --epochs` (bench/daemon_bench.cc).
//
// Per epoch: camsim restarted at the epoch's scene time, the daemon restarted on the same state
// directory (the keyframes and the learnt roll carry over as through a season), config/demo.json's
// patrol on the scenario's site; served area, truth, error, sigma and its parts, coverage, patrol
// time against the mechanical bound, RSS during the patrol, 3 s after it (streams open) and
// between patrols (streams paused), and where the error lies against the truth (at the true
// edge, near it, far from it, along the shore).
#pragma once

#include <sys/types.h>

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace icewatch::bench {

struct DaemonSeasonOptions {
  std::string scenario;       // scenario JSON (required)
  std::string epochs = "all";  // "all", "N" (the first N), or 1-based "I-J" / "I,J,K"
  // Camera noise seeds: empty runs the scenario's own camera seeds; seed s gives camera i the
  // seed s * 7919 + i * 104729 + 1 (as `bench accuracy --seeds`), one season per seed.
  std::vector<unsigned> seeds;
  int fps = 2;                // camsim's RTSP frame rate, frames/s, in [1, 30]
  bool shore_pass = true;     // config/demo.json's patrol with its shore pass
  // As an installer in autumn: when the season's first epoch is open water, declare it before
  // that patrol (POST /api/v1/references/open-water), so the daemon records each station's
  // open-water reference (the later epochs are judged with it). --no-open-water-declaration: off.
  bool declare_open_water = true;
  std::string json_out;       // "" : no JSON file
  std::string score_db;       // not "": score this stored season (ScoreStoredSeason), run nothing
  double between_patrols_s = 16.0;  // RSS "between patrols" this long after the patrol, s, >= 0
  void Check() const;  // throws std::invalid_argument naming the option (--epochs, --fps, ...)
};

// Parses the command line of `icewatch bench daemon` / `daemon_bench --epochs` (--scenario F
// --epochs SPEC --seeds N,M --fps N --json OUT --no-shore-pass --no-open-water-declaration
// --between-s S --score-db DB); every error names
// its option. default_scenario fills --scenario when it is not given ("" : required).
DaemonSeasonOptions ParseDaemonSeasonArgs(const std::vector<std::string>& args,
                                          const std::string& default_scenario);

// The 0-based epoch indices an --epochs spec selects out of n; throws naming --epochs.
std::vector<int> SelectEpochs(const std::string& spec, int n);

// Where the served ice differs from the truth, in m2, by distance of the differing area to the
// true ice edge: at it (<= edge_band_m), near (<= near_band_m) and far; the shore strip
// (<= shore_band_m inside the shoreline) apart, whatever its distance to the edge.
struct TruthSplit {
  double edge_band_m = 1.0, near_band_m = 5.0, shore_band_m = 2.0;
  double served_polygons_m2 = 0.0, truth_m2 = 0.0;  // inside the reservoir, rasterised
  // false: served ice where the truth has water; missed: truth ice served as water.
  double false_edge_m2 = 0.0, missed_edge_m2 = 0.0;
  double false_near_m2 = 0.0, missed_near_m2 = 0.0;
  double false_far_m2 = 0.0, missed_far_m2 = 0.0;
  double false_shore_m2 = 0.0, missed_shore_m2 = 0.0;
  double truth_edge_length_m = 0.0;  // the true ice/water boundary inside the reservoir
  nlohmann::json Json() const;
  std::string Line() const;  // "edge +a/-b, near +c/-d, far +e/-f, shore +g/-h m2"
};

using EnuRing2 = std::vector<Eigen::Vector2d>;  // [e, n], not closed
using EnuPolygon2 = std::vector<EnuRing2>;       // exterior, then holes

// Rasterises both at pixel_m inside the reservoir ring.
TruthSplit CompareWithTruth(const std::vector<EnuPolygon2>& served,
                            const std::vector<EnuPolygon2>& truth, const EnuRing2& reservoir,
                            double pixel_m = 0.1);

struct DaemonEpochRow {
  unsigned seed = 0;  // 0 with seeded = false: the scenario's own
  bool seeded = false;
  std::string epoch, scene_time;
  double served_m2 = 0.0, truth_m2 = 0.0, error_m2 = 0.0, error_pct = 0.0, sigma_m2 = 0.0;
  double coverage = 0.0;
  double observed_ice_m2 = 0.0, estimated_ice_m2 = 0.0, unobserved_area_m2 = 0.0;
  int stations = 0;
  double patrol_s = 0.0, bound_s = 0.0;
  double rss_peak_mb = 0.0, rss_after_mb = 0.0, rss_between_mb = 0.0;
  nlohmann::json uncertainty;  // the sigma's parts as the daemon serves them
  TruthSplit split;
  // Served as open water under the operator's declaration (method "declared-open-water"): the
  // operator's word, not a measurement; it counts for the accuracy, not for the sigma check.
  // measured_m2: what the pipeline measured of that patrol (uncertainty.measured_area_m2).
  bool declared = false;
  double measured_m2 = 0.0;
};

struct DaemonSeasonReport {
  std::string scenario, state_dir;
  double reservoir_area_m2 = 0.0;
  std::vector<DaemonEpochRow> rows;
};

// Runs the season(s), printing each row to `out` as it comes (null: quiet). Throws
// std::runtime_error when a process does not start or a patrol gives no measurement.
DaemonSeasonReport RunDaemonSeason(const DaemonSeasonOptions& options, std::FILE* out);

// Scores the measurements a season stored (a state directory's icewatch.db, oldest first, one per
// selected epoch in order) against the scenario's truth again: served area, sigma and its parts,
// the truth split. Patrol time, bound and RSS are not stored (0).
std::vector<DaemonEpochRow> ScoreStoredSeason(const std::string& db_path,
                                              const std::string& scenario_path,
                                              const std::string& epochs = "all");

struct DaemonSeasonSummary {
  double max_abs_error_pct = 0.0, median_abs_error_pct = 0.0;
  int within_2_sigma = 0, cases = 0;
  int sigma_cases = 0;  // the measured patrols (declared ones left out of the sigma check)
  double rms_error_m2 = 0.0, rms_sigma_m2 = 0.0;
  double worst_patrol_ratio = 0.0;
  double peak_rss_mb = 0.0, max_between_rss_mb = 0.0;
  // The targets.
  bool accuracy_ok = false;  // every |error| <= 0.3 % and the median epoch's <= 0.1 %
  bool sigma_ok = false;     // >= 95 % within 2 sigma and RMS sigma <= 3x RMS error
  bool patrol_ok = false;    // every patrol <= 1.3x its bound
  bool rss_ok = false;       // <= 200 MB during and between patrols
  bool runtime_measured = false;  // patrol times and RSS were measured (not --score-db)
};
DaemonSeasonSummary Summarise(const std::vector<DaemonEpochRow>& rows);
std::string SummaryText(const DaemonSeasonSummary& s);
std::string RowHeader();
std::string RowLine(const DaemonEpochRow& row);
nlohmann::json DaemonSeasonJson(const DaemonSeasonReport& report);

// Helpers daemon_bench's other modes share.
long RssKb(pid_t pid);
// The camsim route's floor per measurement: per station, the slower camera's move (the
// scenario's PTZ speeds, from where the head was) plus its settle time.
std::vector<double> CamsimBounds(const std::string& scenario_path, const std::string& db_path,
                                 const std::vector<std::int64_t>& ids, double speed);

}  // namespace icewatch::bench
