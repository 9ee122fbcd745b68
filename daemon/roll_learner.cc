#include "daemon/roll_learner.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace icewatch::daemon {

namespace {

constexpr const char* kFormat = "icewatch-roll-selfcal/1";

double Number(const nlohmann::json& o, const char* key, const std::string& where) {
  if (!o.contains(key) || !o.at(key).is_number() || !std::isfinite(o.at(key).get<double>())) {
    throw std::invalid_argument(where + "." + key + ": a finite number is required");
  }
  return o.at(key).get<double>();
}

}  // namespace

nlohmann::json RollStateToJson(const std::map<std::string, StoredRoll>& rolls) {
  nlohmann::json cams = nlohmann::json::object();
  for (const auto& [id, r] : rolls) {
    if (!r.learnt.known) continue;
    cams[id] = {{"roll_correction_deg", r.learnt.roll_correction_deg},
                {"variance_deg2", r.learnt.variance_deg2},
                {"patrols", r.learnt.patrols},
                {"calibration_roll_deg", r.calibration_roll_deg}};
  }
  return {{"format", kFormat}, {"cameras", cams}};
}

std::map<std::string, StoredRoll> RollStateFromJson(const nlohmann::json& j,
                                                    const std::string& where) {
  if (!j.is_object() || j.value("format", "") != kFormat) {
    throw std::invalid_argument(where + ": $.format must be \"" + std::string(kFormat) + "\"");
  }
  if (!j.contains("cameras") || !j.at("cameras").is_object()) {
    throw std::invalid_argument(where + ": $.cameras must be an object");
  }
  std::map<std::string, StoredRoll> out;
  for (auto it = j.at("cameras").begin(); it != j.at("cameras").end(); ++it) {
    const std::string at = where + ": $.cameras." + it.key();
    if (!it.value().is_object()) throw std::invalid_argument(at + ": must be an object");
    StoredRoll r;
    r.learnt.known = true;
    r.learnt.roll_correction_deg = Number(it.value(), "roll_correction_deg", at);
    r.learnt.variance_deg2 = Number(it.value(), "variance_deg2", at);
    r.learnt.patrols = static_cast<int>(Number(it.value(), "patrols", at));
    r.calibration_roll_deg = Number(it.value(), "calibration_roll_deg", at);
    if (!(r.learnt.variance_deg2 > 0.0) || std::abs(r.learnt.roll_correction_deg) > 5.0 ||
        r.learnt.patrols < 1) {
      throw std::invalid_argument(at + ": needs variance_deg2 > 0, |roll_correction_deg| <= 5 " +
                                  "and patrols >= 1");
    }
    out[it.key()] = r;
  }
  return out;
}

RollLearner::RollLearner(std::string path) : path_(std::move(path)) {
  if (path_.empty()) return;
  std::ifstream in(path_);
  if (!in) return;  // nothing learnt yet
  try {
    stored_ = RollStateFromJson(nlohmann::json::parse(in), path_);
    for (const auto& [id, r] : stored_) {
      spdlog::info(
          "roll self-calibration: {} roll correction {:+.3f} deg from {} patrol(s) "
          "loaded from {}",
          id, r.learnt.roll_correction_deg, r.learnt.patrols, path_);
    }
  } catch (const std::exception& e) {
    spdlog::error("roll self-calibration: {} ignored, starting over: {}", path_, e.what());
    stored_.clear();
  }
}

RollLearner::RollLearner(Store* store, const std::string& legacy_path) : store_(store) {
  try {
    for (const LearntRollRecord& r : store_->LearntRolls()) {
      StoredRoll s;
      s.learnt.known = true;
      s.learnt.roll_correction_deg = r.roll_correction_deg;
      s.learnt.variance_deg2 = r.variance_deg2;
      s.learnt.patrols = r.patrols;
      s.calibration_roll_deg = r.calibration_roll_deg;
      stored_[r.camera_id] = s;
      spdlog::info(
          "roll self-calibration: {} roll correction {:+.3f} deg from {} patrol(s) loaded from "
          "the database",
          r.camera_id, r.roll_correction_deg, r.patrols);
    }
  } catch (const StoreError& e) {
    spdlog::error("roll self-calibration: learnt rolls not read, starting over: {}", e.what());
  }
  if (!stored_.empty() || legacy_path.empty()) return;
  std::ifstream in(legacy_path);
  if (!in) return;
  try {
    stored_ = RollStateFromJson(nlohmann::json::parse(in), legacy_path);
    for (const auto& [id, r] : stored_) {
      store_->PutLearntRoll({id, r.learnt.roll_correction_deg, r.learnt.variance_deg2,
                             r.learnt.patrols, r.calibration_roll_deg, Clock::now()});
    }
    spdlog::info("roll self-calibration: {} camera(s) imported from {} into the database",
                 stored_.size(), legacy_path);
  } catch (const std::exception& e) {
    spdlog::error("roll self-calibration: {} not imported: {}", legacy_path, e.what());
  }
}

void RollLearner::Forget() {
  Wait();
  stored_.clear();
  state_ = {};
  ids_.clear();
  calibration_rolls_.clear();
}

void RollLearner::Sync(const std::vector<measure::PipelineCamera>& cameras) {
  std::vector<std::string> ids;
  std::vector<double> rolls;
  for (const auto& c : cameras) {
    ids.push_back(c.id);
    rolls.push_back(c.calibration.mount.roll_deg);
  }
  if (ids == ids_ && rolls == calibration_rolls_) return;
  state_ = {};
  state_.cameras.resize(cameras.size());
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    auto it = stored_.find(ids[k]);
    if (it == stored_.end()) continue;
    if (std::abs(it->second.calibration_roll_deg - rolls[k]) > 1e-9) {
      spdlog::info(
          "roll self-calibration: {}'s calibration roll changed ({:.4f} -> {:.4f} deg): "
          "its learnt roll starts over",
          ids[k], it->second.calibration_roll_deg, rolls[k]);
      continue;
    }
    state_.cameras[k] = it->second.learnt;
  }
  ids_ = std::move(ids);
  calibration_rolls_ = std::move(rolls);
}

int RollLearner::Apply(const std::vector<measure::PipelineCamera>& cameras, double surface_up_m,
                       const measure::StationPipelineOptions& options,
                       std::vector<measure::StationResult>* stations) {
  Wait();
  Sync(cameras);
  const int n = measure::ApplyLearntRoll(cameras, surface_up_m, options, state_, stations);
  if (n > 0) spdlog::debug("roll self-calibration: learnt roll applied to {} camera(s)", n);
  return n;
}

void RollLearner::Learn(std::vector<measure::PipelineCamera> cameras, double surface_up_m,
                        measure::StationPipelineOptions options,
                        std::vector<measure::StationResult> stations) {
  Wait();
  Sync(cameras);
  worker_ = std::thread([this, cameras = std::move(cameras), surface_up_m, options,
                         stations = std::move(stations)]() mutable {
    try {
      const auto fits =
          measure::SelfCalibrateRoll(cameras, surface_up_m, options, {}, &stations, &state_);
      for (const measure::RollFit& f : fits) {
        spdlog::info(
            "roll self-calibration: {} {} ({} anchors in {} views, std error {:.3f} deg): "
            "roll correction {:+.3f} deg for the next patrol",
            cameras[f.camera].id, f.measured ? "fitted" : "not fitted", f.anchors, f.views,
            f.std_error_deg, f.roll_correction_deg);
      }
      Save(cameras);
    } catch (const std::exception& e) {
      spdlog::error("roll self-calibration failed: {}", e.what());
    }
  });
}

void RollLearner::Save(const std::vector<measure::PipelineCamera>& cameras) {
  for (std::size_t k = 0; k < cameras.size() && k < state_.cameras.size(); ++k) {
    if (!state_.cameras[k].known) continue;
    stored_[cameras[k].id] = {state_.cameras[k], cameras[k].calibration.mount.roll_deg};
    if (store_ == nullptr) continue;
    const StoredRoll& r = stored_[cameras[k].id];
    try {
      store_->PutLearntRoll({cameras[k].id, r.learnt.roll_correction_deg, r.learnt.variance_deg2,
                             r.learnt.patrols, r.calibration_roll_deg, Clock::now()});
    } catch (const StoreError& e) {
      spdlog::error("roll self-calibration: {}'s roll not stored (kept in memory): {}",
                    cameras[k].id, e.what());
    }
  }
  if (store_ != nullptr || path_.empty()) return;
  // Written aside and renamed: a crash mid-write leaves the previous file.
  const std::string tmp = path_ + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << RollStateToJson(stored_).dump(2) << "\n";
    if (!out.flush()) {
      spdlog::error("roll self-calibration: cannot write {}: the learnt roll is kept in memory",
                    tmp);
      return;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path_, ec);
  if (ec) spdlog::error("roll self-calibration: cannot replace {}: {}", path_, ec.message());
}

std::map<std::string, StoredRoll> RollLearner::Learnt() {
  Wait();
  return stored_;
}

}  // namespace icewatch::daemon
