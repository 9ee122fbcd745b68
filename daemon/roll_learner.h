// Each camera's roll learnt from the patrols' stereo anchors (measure/roll_selfcal: the GCP
// calibration's roll is the weak part of the pose), kept in the SQLite store (table learnt_rolls;
// before schema 2 a roll_selfcal.json beside the database, imported once) so that a restart
// does not start over. A patrol's measurement gets the roll learnt so far; its own fit (six
// re-runs of every station's stereo step) runs on a thread after the measurement, for the next
// patrol, so the patrol does not wait for it.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "daemon/store.h"
#include "measure/roll_selfcal.h"
#include "measure/station_pipeline.h"

namespace icewatch::daemon {

// One camera's learnt roll as stored: the correction is relative to the calibration's roll,
// so it is kept only while that roll is unchanged.
struct StoredRoll {
  measure::RollSelfCalState::Camera learnt;
  double calibration_roll_deg = 0.0;
};

// {"format": "icewatch-roll-selfcal/1", "cameras": {id: {"roll_correction_deg",
// "variance_deg2", "patrols", "calibration_roll_deg"}}}
nlohmann::json RollStateToJson(const std::map<std::string, StoredRoll>& rolls);
// Throws std::invalid_argument naming `where` and the JSON path of a bad field.
std::map<std::string, StoredRoll> RollStateFromJson(const nlohmann::json& j,
                                                    const std::string& where);

class RollLearner {
 public:
  // path: the state file ("" keeps the learnt roll in memory only). A missing file starts
  // empty; an unreadable or invalid one is logged and ignored (the daemon goes on).
  explicit RollLearner(std::string path = "");
  // store: where the learnt rolls are kept (not null). legacy_path: a roll_selfcal.json of an
  // older icewatchd, imported into the store when the store has none ("" for none).
  RollLearner(Store* store, const std::string& legacy_path);
  ~RollLearner() { Wait(); }
  RollLearner(const RollLearner&) = delete;
  RollLearner& operator=(const RollLearner&) = delete;

  // Returns how many cameras got a learnt roll.
  int Apply(const std::vector<measure::PipelineCamera>& cameras, double surface_up_m,
            const measure::StationPipelineOptions& options,
            std::vector<measure::StationResult>* stations);
  // `stations` as measured (before Apply). Fits on a thread, then saves the state.
  void Learn(std::vector<measure::PipelineCamera> cameras, double surface_up_m,
             measure::StationPipelineOptions options, std::vector<measure::StationResult> stations);
  // Waits for a running fit, then the learnt rolls by camera id (for tests and logs).
  std::map<std::string, StoredRoll> Learnt();
  // Forgets every learnt roll in memory (waits for a running fit first); the store's rows are
  // deleted by Store::DeleteLearnt. The next patrol starts over from the calibration's roll.
  void Forget();

 private:
  void Wait() {
    if (worker_.joinable()) worker_.join();
  }
  // The state is by camera index: rebuilt from the stored rolls by id when the camera list
  // changes; a camera whose calibration roll changed starts over.
  void Sync(const std::vector<measure::PipelineCamera>& cameras);
  void Save(const std::vector<measure::PipelineCamera>& cameras);

  Store* store_ = nullptr;
  std::string path_;
  std::map<std::string, StoredRoll> stored_;  // as loaded / last saved
  measure::RollSelfCalState state_;  // only the worker or (after Wait) the caller touches it
  std::vector<std::string> ids_;
  std::vector<double> calibration_rolls_;
  std::thread worker_;
};

}  // namespace icewatch::daemon
