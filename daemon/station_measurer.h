// The daemon's one seam to measure/: the frames and reported poses of every camera at every
// station of a patrol, plus the site, in; one ice measurement out. Implementations live in
// station_measurer.cc; the patrol runner knows only this interface.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "daemon/config.h"
#include "daemon/store.h"
#include "drivers/frame_source.h"

namespace icewatch::daemon {

// One camera at one station, as the camera worker left it.
struct StationCapture {
  std::string camera_id;
  std::string station;
  std::string status = "ok";  // "ok" or the failure ("camera_down", "move_timeout", "no_frame")
  std::string detail;
  std::optional<drivers::Frame> frame;
  std::optional<drivers::PtzPosition> reported;  // read back after the frame
  drivers::Clock::time_point steady_at;          // when the camera was idle and steady
  bool ok() const { return status == "ok"; }
};

struct StationObservations {
  std::string station;
  std::vector<StationCapture> captures;  // one per camera targeted by the station
};

struct CameraObservationStats {
  std::string camera_id;
  std::string station;
  std::optional<drivers::PtzPosition> refined;             // pose after registration, if done
  nlohmann::json segmentation = nlohmann::json::object();  // e.g. ice/water pixel shares
  cv::Mat overlay;                                         // frame with the edge drawn
};

using EnuRing = std::vector<Eigen::Vector2d>;  // [e, n], not closed
using EnuPolygon = std::vector<EnuRing>;       // exterior (CCW), then holes

struct IceMeasurement {
  std::optional<double> area_m2;        // the whole reservoir's: observed + estimated
  std::optional<double> area_sigma_m2;  // measure/area_uncertainty.h
  std::optional<double> ice_fraction;   // area_m2 / the reservoir's area
  double coverage = 0.0;  // share of the reservoir observed, 0..1
  // The split of area_m2 (absent for methods that do not map): the ice seen, and the ice
  // estimated in the unobserved part (unobserved_area_m2) with its own sigma.
  std::optional<double> observed_ice_m2;
  std::optional<double> unobserved_area_m2;
  std::optional<double> estimated_ice_m2;
  std::optional<double> estimated_ice_sigma_m2;
  nlohmann::json uncertainty = nlohmann::json::object();  // the sigma's parts (diagnostics)
  std::string method;
  std::vector<EnuPolygon> polygons;
  std::vector<CameraObservationStats> stats;
  std::string note;  // why a value is missing, if one is
  // Set when the patrol ran under the operator's open-water declaration (it recorded the
  // open-water references): the patrol is served as open water, ice 0 with sigma 0 and no
  // polygons, and method "declared-open-water"; what the pipeline measured stays in
  // uncertainty.measured_*. open_water_patrol: its number among the declaration's patrols.
  std::optional<std::int64_t> open_water_declaration_id;
  int open_water_patrol = 0;
};

// One patrol's measurement, fed station by station in patrol order. The patrol runner hands a
// station over as soon as its captures are in, on a measuring thread, so station k is measured
// while the cameras move to station k+1 (the patrol's duration is then the moves, not the sum
// of moves and measurements).
class PatrolMeasurement {
 public:
  virtual ~PatrolMeasurement() = default;
  // The station's per-camera stats, overlays included (the runner writes them right away).
  virtual std::vector<CameraObservationStats> AddStation(const StationObservations& station) = 0;
  // After the last station: the patrol's measurement. Its `stats` stay empty (AddStation gave
  // them station by station).
  virtual IceMeasurement Finish() = 0;
};

class StationMeasurer {
 public:
  virtual ~StationMeasurer() = default;
  // config must outlive the returned measurement.
  virtual std::unique_ptr<PatrolMeasurement> Begin(const Config& config) = 0;
  // All stations at once: Begin, AddStation each, Finish, with every station's stats gathered.
  IceMeasurement Measure(const std::vector<StationObservations>& stations, const Config& config);

  struct LearntCounts {
    int references = 0;  // reference keyframes forgotten
    int rolls = 0;       // learnt camera rolls forgotten
  };
  // Forgets what the patrols learnt (reference keyframes, learnt rolls), in memory and in the
  // store; the next patrol starts over. Not while a patrol runs (the caller makes sure).
  virtual LearntCounts ForgetLearnt() { return {}; }
};

// measurement.method "fixed": reports fixed_area_m2 scaled by the stations covered (tests, dry
// runs). "stereo": the measure/ pipeline; what it learns is kept in `store` (null: in memory,
// and the learnt roll in roll_selfcal.json beside the database). The open-water appearance
// references need the store: they are recorded only under an open-water declaration stored
// there (Store::DeclareOpenWater), and without a store none is recorded or used.
std::unique_ptr<StationMeasurer> MakeStationMeasurer(const Config& config, Store* store = nullptr);

// Share of stations at which every targeted camera delivered a frame.
double StationCoverage(const std::vector<StationObservations>& stations);

}  // namespace icewatch::daemon
