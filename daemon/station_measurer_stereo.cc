// measurement.method "stereo": the measure/ pipeline per station as the benchmark runs it (each
// frame registered to its station's reference keyframe, or fitted to the surveyed shoreline
// where it has none; ROI, segmentation, edge, stereo triangulation), fused over the patrol on the
// BEV ice map. The keyframes, the open-water appearance references and the learnt roll are kept
// in the store (daemon/reference_keyframes.h, daemon/roll_learner.h).
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>

#include "daemon/reference_keyframes.h"
#include "daemon/roll_learner.h"
#include "daemon/station_measurer.h"
#include "daemon/station_planner.h"
#include "measure/area_uncertainty.h"
#include "measure/calibration.h"
#include "measure/station_pipeline.h"

namespace icewatch::daemon {

namespace {

measure::CameraCalibration DefaultCalibration(const CameraConfig& c) {
  measure::CameraCalibration cal;
  cal.mount.pan_zero_azimuth_deg = c.mapping.pan_zero_azimuth_deg;
  cal.mount.tilt_offset_deg = c.mapping.tilt_offset_deg;
  cal.focal_scale_by_zoom = {{0.0, 1.0}};
  return cal;
}

using Calibrations = std::map<std::string, measure::CameraCalibration>;

// Beside the database (the state directory under systemd); none for an in-memory database.
std::string RollStatePath(const Config& config) {
  const std::string& db = config.storage.database;
  if (db.empty() || db == ":memory:") return "";
  return (std::filesystem::path(db).parent_path() / "roll_selfcal.json").string();
}

// One patrol: each station through the station pipeline as it arrives, fused at the end.
class PipelinePatrol : public PatrolMeasurement {
 public:
  // previous: the last patrol's map raster (read, then replaced by this patrol's).
  PipelinePatrol(const Config& config, const Calibrations& calibrations, RollLearner* roll,
                 ReferenceBook* references, AppearanceBook* appearance,
                 const ReferencePolicy& policy, std::shared_ptr<measure::IceMap>* previous)
      : config_(config),
        roll_(roll),
        references_(references),
        appearance_(appearance),
        policy_(policy),
        previous_(previous) {
    // The open-water references as they stand when the patrol starts (a reset during the patrol
    // takes effect from the next one), and the patrol run the runner began for it.
    for (AppearanceRecord& r : appearance_->List()) {
      open_water_[{r.station, r.camera_id}] = std::move(r);
    }
    run_ = appearance_->RunningPatrol();
    for (const auto& c : config.cameras) {
      measure::PipelineCamera pc;
      pc.id = c.id;
      pc.center_in_enu = c.position_enu;
      pc.lens = LensDatasheetOf(c.lens);
      auto cal = calibrations.find(c.id);
      pc.calibration = cal != calibrations.end() ? cal->second : DefaultCalibration(c);
      // The i-th GCP carries ArUco marker i (the calibration's convention).
      for (std::size_t i = 0; i < config.site.gcps.size(); ++i) {
        pc.markers.push_back(
            {config.site.gcps[i].id, static_cast<int>(i), config.site.gcps[i].enu});
      }
      index_[c.id] = static_cast<int>(cameras_.size());
      calibration_keys_.push_back(measure::CalibrationToJson(pc.calibration).dump());
      cameras_.push_back(pc);
    }
    // Refined against the station's keyframe where one is stored; a frame without one (the
    // first patrol) or that does not register is fitted to the shoreline itself
    // (measure/shoreline_fit.h), and one whose fit fails keeps its reported pose and the stereo
    // anchors' depression correction.
    options_.method = measure::PipelineMethod::kStereoRefined;
  }

  std::vector<CameraObservationStats> AddStation(const StationObservations& st) override {
    std::vector<CameraObservationStats> out;
    std::vector<measure::StationFrame> frames;
    for (const auto& c : st.captures) {
      if (!c.ok() || !c.frame || !c.reported || !index_.count(c.camera_id)) continue;
      frames.push_back({index_[c.camera_id], c.frame->image, c.reported->pan_deg,
                        c.reported->tilt_deg, c.reported->zoom});
    }
    if (frames.empty()) return out;
    measure::KeyframeStore keyframes;  // this station's, decoded for it only (memory)
    std::map<int, ReferenceRecord> used;
    LoadKeyframes(st.station, frames, &keyframes, &used);
    measure::AppearanceStore appearance;  // this station's open-water references
    const std::set<int> with_reference = LoadOpenWater(st.station, frames, &appearance);
    for (const auto& f : frames) {
      reported_[{st.station, cameras_[f.camera].id}] = {f.pan_deg, f.tilt_deg, f.zoom};
    }
    try {
      results_.push_back(
          measure::ProcessStation(st.station, frames, cameras_, config_.site.shoreline_enu,
                                  config_.site.surface_up_m, &keyframes, options_, &appearance));
    } catch (const std::exception& e) {
      spdlog::error("station {}: measurement failed: {}", st.station, e.what());
      return out;
    }
    UpdateKeyframes(st, frames, results_.back(), used);
    // The ROI is not read after the station (the merge and the roll fit take the masks): a 1080p
    // frame's worth per view less to hold through a 36-station patrol.
    for (auto& c : results_.back().cameras) c.roi.release();
    // The masks are held run-length encoded until the merge (tens of kB a view, not 2 MB); the
    // stereo re-runs, the merge and the area uncertainty read them packed or decode one at a time.
    measure::PackMasks(&results_.back());
    for (const auto& r : results_.back().cameras) {
      CameraObservationStats s;
      s.camera_id = cameras_[r.camera].id;
      s.station = st.station;
      s.segmentation = {{"roi_pixels", r.segmentation.roi_pixels},
                        {"ice_pixels", r.segmentation.ice_pixels},
                        {"water_pixels", r.segmentation.water_pixels},
                        {"ice_fraction", r.segmentation.ice_fraction},
                        {"decision", r.segmentation.decision},
                        {"edges", r.edges.size()},
                        {"depression_correction_deg", r.depression_correction_deg},
                        {"keyframe", used.count(r.camera) > 0},
                        {"open_water_reference", with_reference.count(r.camera) > 0}};
      if (r.refinement) {
        s.segmentation["registration"] = {{"accepted", r.refinement->accepted},
                                          {"reason", r.refinement->reason},
                                          {"quality", r.refinement->quality}};
      }
      if (r.shoreline_fit) {
        const measure::ShorelineFitResult& f = *r.shoreline_fit;
        s.segmentation["shoreline_fit"] = {{"accepted", f.accepted},
                                           {"reason", f.reason},
                                           {"samples", f.samples},
                                           {"rms_px", f.rms_px},
                                           {"correction_deg",
                                            {{"azimuth", f.correction_deg[0]},
                                             {"depression", f.correction_deg[1]},
                                             {"roll", f.correction_deg[2]}}}};
      }
      for (const auto& f : frames) {
        if (f.camera != r.camera) continue;
        s.overlay = f.image.clone();
        for (const auto& e : r.edges) {
          std::vector<cv::Point> pts;
          for (const auto& p : e.points) pts.emplace_back(cvRound(p.x), cvRound(p.y));
          cv::polylines(s.overlay, pts, false, cv::Scalar(0, 0, 255), 2);
        }
      }
      out.push_back(std::move(s));
    }
    return out;
  }

  IceMeasurement Finish() override {
    IceMeasurement m;
    m.method = "stereo";
    if (results_.empty()) {
      m.note = "no station gave frames to measure";
      return m;
    }
    const std::optional<std::pair<std::int64_t, int>> declared = RecordDeclaredOpenWater();
    std::vector<measure::StationResult> as_measured = results_;  // the images are shared
    roll_->Apply(cameras_, config_.site.surface_up_m, options_, &results_);
    measure::IceMap map = measure::MergePatrol(results_, cameras_, config_.site.shoreline_enu,
                                               config_.site.surface_up_m);
    roll_->Learn(cameras_, config_.site.surface_up_m, options_, std::move(as_measured));
    // The whole reservoir: the unobserved part estimated (its surroundings, or the previous
    // patrol's map), and the sigma from the error sources that dominate.
    const measure::UnobservedEstimate unobserved =
        measure::EstimateUnobserved(map, previous_->get());
    const measure::AreaUncertainty u = measure::EstimateAreaUncertainty(
        map, measure::PatrolObservations(results_, cameras_), config_.site.surface_up_m,
        map.area_sigma_m2, unobserved.sigma_m2);
    m.area_m2 = map.ice_area_m2 + unobserved.ice_m2;
    m.area_sigma_m2 = u.total_sigma_m2;
    m.ice_fraction = map.reservoir_area_m2 > 0.0 ? *m.area_m2 / map.reservoir_area_m2 : 0.0;
    m.coverage = map.coverage;
    m.observed_ice_m2 = map.ice_area_m2;
    m.unobserved_area_m2 = unobserved.area_m2;
    m.estimated_ice_m2 = unobserved.ice_m2;
    m.estimated_ice_sigma_m2 = unobserved.sigma_m2;
    // Every part of the sigma (AreaUncertainty::Json), and where the unobserved estimate came from.
    m.uncertainty = u.Json();
    m.uncertainty["unobserved_regions"] = unobserved.regions;
    m.uncertainty["unobserved_from_previous_m2"] = unobserved.from_previous_m2;
    spdlog::info(
        "patrol map: observed ice {:.0f} m2 over {:.0f} m2; unobserved {:.0f} m2 in {} region(s) "
        "estimated {:.0f} m2 ice (sigma {:.0f}); sigma {:.0f} m2 = edge {:.0f} ({:.0f} m, "
        "median s_n {:.3f} m) + points {:.0f} + unobserved {:.0f}",
        map.ice_area_m2, map.observed_area_m2, unobserved.area_m2, unobserved.regions,
        unobserved.ice_m2, unobserved.sigma_m2, u.total_sigma_m2, u.edge_sigma_m2,
        u.edge_length_m, u.median_normal_sigma_m, u.random_sigma_m2, u.unobserved_sigma_m2);
    // Only the raster is kept for the next patrol (a few MB).
    auto keep = std::make_shared<measure::IceMap>();
    keep->raster = map.raster;
    keep->raster_origin_en = map.raster_origin_en;
    keep->cell_m = map.cell_m;
    m.polygons = map.ice_polygons;
    if (declared) ServeDeclaredOpenWater(declared->first, declared->second, &m, &keep->raster);
    *previous_ = std::move(keep);
    return m;
  }

 private:
  // The stored keyframes of the station's cameras that still match their frames.
  void LoadKeyframes(const std::string& station, const std::vector<measure::StationFrame>& frames,
                     measure::KeyframeStore* keyframes, std::map<int, ReferenceRecord>* used) {
    for (const auto& f : frames) {
      const std::string& id = cameras_[f.camera].id;
      std::optional<ReferenceRecord> r = references_->Find(station, id);
      if (!r) continue;
      std::string why;
      if (!ReferenceMatches(*r, {f.pan_deg, f.tilt_deg, f.zoom}, calibration_keys_[f.camera],
                            policy_, &why)) {
        spdlog::info("station {} [{}]: stored keyframe not used ({}): a new one is built", station,
                     id, why);
        continue;
      }
      try {
        measure::KeyframeStore::Keyframe key = KeyframeFromReference(*r);
        if (key.gray.size() != f.image.size()) {
          spdlog::info("station {} [{}]: stored keyframe is {}x{}, the frame {}x{}: not used",
                       station, id, key.gray.cols, key.gray.rows, f.image.cols, f.image.rows);
          continue;
        }
        keyframes->Set(station, id, std::move(key));
        r->image.clear();
        r->land.clear();
        (*used)[f.camera] = std::move(*r);
      } catch (const std::exception& e) {
        spdlog::error("station {} [{}]: stored keyframe unreadable ({}): a new one is built",
                      station, id, e.what());
      }
    }
  }

  // The station's open-water references of its cameras whose stored pose matches the frame's,
  // into `store`; returns those cameras. A reference's frame count stays in the record (the
  // segmentation reads only its statistics).
  std::set<int> LoadOpenWater(const std::string& station,
                              const std::vector<measure::StationFrame>& frames,
                              measure::AppearanceStore* store) {
    std::set<int> loaded;
    for (const auto& f : frames) {
      const std::string& id = cameras_[f.camera].id;
      auto it = open_water_.find({station, id});
      if (it == open_water_.end()) continue;
      std::string why;
      if (!PoseMatches(it->second.reported, {f.pan_deg, f.tilt_deg, f.zoom}, policy_, &why)) {
        spdlog::info("station {} [{}]: open-water reference not used ({})", station, id, why);
        continue;
      }
      try {
        store->AddOpenWater(station, id, AppearanceStatsFromJson(it->second));
        loaded.insert(f.camera);
      } catch (const std::exception& e) {
        spdlog::error("station {} [{}]: {}: not used", station, id, e.what());
      }
    }
    return loaded;
  }

  // The operator declared the reservoir open water for this patrol: that is what it serves
  // (ice 0, sigma 0, no polygons), with the declaration's provenance; the pipeline's own figures
  // (its frames judged before their references existed) stay in the uncertainty as measured_*.
  // The raster kept for the next patrol's unobserved estimate is water everywhere inside.
  static void ServeDeclaredOpenWater(std::int64_t declaration_id, int patrol, IceMeasurement* m,
                                     cv::Mat1b* raster) {
    m->uncertainty["measured_area_m2"] = m->area_m2 ? nlohmann::json(*m->area_m2) : nullptr;
    m->uncertainty["measured_area_sigma_m2"] =
        m->area_sigma_m2 ? nlohmann::json(*m->area_sigma_m2) : nullptr;
    m->uncertainty["measured_observed_ice_m2"] =
        m->observed_ice_m2 ? nlohmann::json(*m->observed_ice_m2) : nullptr;
    m->method = "declared-open-water";
    m->area_m2 = 0.0;
    m->area_sigma_m2 = 0.0;
    m->ice_fraction = 0.0;
    m->observed_ice_m2 = 0.0;
    m->estimated_ice_m2 = 0.0;
    m->estimated_ice_sigma_m2 = 0.0;
    m->polygons.clear();
    m->open_water_declaration_id = declaration_id;
    m->open_water_patrol = patrol;
    for (int r = 0; r < raster->rows; ++r) {
      unsigned char* p = raster->ptr(r);
      for (int c = 0; c < raster->cols; ++c) {
        if (p[c] != measure::kCellOutside) p[c] = measure::kCellWater;
      }
    }
    spdlog::info(
        "open water declared ({}): patrol {} served as open water (the pipeline measured {} of "
        "ice)",
        declaration_id, patrol,
        m->uncertainty["measured_area_m2"].is_number()
            ? fmt::format("{:.0f} m2", m->uncertainty["measured_area_m2"].get<double>())
            : std::string("nothing"));
  }

  // While the operator's open-water declaration is active: every station's surface of this
  // patrol folded into its camera's reference (measure::RecordOpenWater, AddToReference; a
  // reference at another pose, or unreadable, is started afresh), stored with the patrol counted
  // against the declaration. Returns the declaration and this patrol's number in it when the
  // patrol was counted (the declaration did not end meanwhile).
  std::optional<std::pair<std::int64_t, int>> RecordDeclaredOpenWater() {
    const Clock::time_point now = Clock::now();
    const std::optional<OpenWaterDeclaration> declared = appearance_->Active(now);
    if (!declared) return std::nullopt;
    measure::AppearanceStore seen;  // this patrol's surfaces, one frame each
    for (const auto& r : results_) measure::RecordOpenWater(r, cameras_, &seen);
    std::vector<AppearanceRecord> records;
    for (const auto& [key, pose] : reported_) {
      const measure::AppearanceReference* frame = seen.Find(key.first, key.second);
      if (frame == nullptr) continue;
      AppearanceRecord rec;
      measure::AppearanceReference ref;
      auto old = open_water_.find(key);
      if (old != open_water_.end() && PoseMatches(old->second.reported, pose, policy_, nullptr)) {
        try {
          ref = AppearanceReferenceOf(old->second);
          rec = old->second;
        } catch (const std::exception& e) {
          spdlog::warn("station {} [{}]: {}: started afresh", key.first, key.second, e.what());
          ref = {};
        }
      }
      if (ref.frames == 0) {
        rec = {};
        rec.station = key.first;
        rec.camera_id = key.second;
        rec.recorded = now;
      }
      measure::AddToReference(frame->open_water, &ref);
      rec.stats_json = AppearanceStatsToJson(ref.open_water);
      rec.frames = ref.frames;
      rec.updated = now;
      rec.reported = pose;
      rec.declaration_id = declared->id;
      rec.patrol_run_id = run_ ? std::optional<std::int64_t>(run_->first) : std::nullopt;
      rec.patrol = run_ ? run_->second : "";
      records.push_back(std::move(rec));
    }
    if (!appearance_->Record(declared->id, now, records)) {
      spdlog::warn("open-water declaration {} ended during the patrol: nothing recorded",
                   declared->id);
      return std::nullopt;
    }
    spdlog::info(
        "open water declared ({}): {} station view(s) recorded as open-water references "
        "(patrol {} of {})",
        declared->id, records.size(), declared->patrols_done + 1, declared->patrols);
    return std::make_pair(declared->id, declared->patrols_done + 1);
  }

  // Keyframes for the cameras that had none (or a poor one for refresh_patrols patrols), from
  // this frame when its pose fits the shoreline or the markers; the quality of the others.
  void UpdateKeyframes(const StationObservations& st,
                       const std::vector<measure::StationFrame>& frames,
                       const measure::StationResult& result,
                       const std::map<int, ReferenceRecord>& used) {
    for (const auto& r : result.cameras) {
      const std::string& id = cameras_[r.camera].id;
      auto u = used.find(r.camera);
      bool build = u == used.end();
      if (!build) {
        const double q = r.refinement && r.refinement->accepted ? r.refinement->quality : 0.0;
        const int poor = q < policy_.refresh_quality ? u->second.poor_patrols + 1 : 0;
        build = poor >= policy_.refresh_patrols;
        if (!build) {
          references_->UpdateQuality(st.station, id, q, poor);
          continue;
        }
        spdlog::info("station {} [{}]: registration poor on {} patrols (quality {:.3f}): "
                     "rebuilding its keyframe",
                     st.station, id, poor, q);
      }
      const measure::StationFrame* frame = nullptr;
      for (const auto& f : frames) frame = f.camera == r.camera ? &f : frame;
      if (frame == nullptr) continue;
      const auto t0 = std::chrono::steady_clock::now();
      std::optional<measure::KeyframeStore::Keyframe> key =
          measure::BuildKeyframe({*frame}, cameras_[r.camera], config_.site.shoreline_enu,
                                 config_.site.surface_up_m, options_);
      // Only an absolute pose is worth keeping: the next frames inherit it.
      if (!key || !(key->absolute_depression_sigma_deg > 0.0)) {
        spdlog::debug("station {} [{}]: no keyframe (its shoreline fit and markers failed)",
                      st.station, id);
        continue;
      }
      Clock::time_point taken = Clock::now();
      for (const auto& c : st.captures) {
        if (c.camera_id == id && c.frame) taken = c.frame->captured_at;
      }
      references_->Put(ReferenceFromKeyframe(*key, st.station, id, taken,
                                             {frame->pan_deg, frame->tilt_deg, frame->zoom},
                                             calibration_keys_[r.camera]));
      spdlog::info("station {} [{}]: reference keyframe stored (depression sigma {:.4f} deg, "
                   "{:.0f} ms)",
                   st.station, id, key->absolute_depression_sigma_deg,
                   std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                       .count());
    }
  }

  const Config& config_;
  RollLearner* roll_;
  ReferenceBook* references_;
  AppearanceBook* appearance_;
  ReferencePolicy policy_;
  std::shared_ptr<measure::IceMap>* previous_;
  std::map<std::pair<std::string, std::string>, AppearanceRecord> open_water_;    // at Begin
  std::map<std::pair<std::string, std::string>, drivers::PtzPosition> reported_;  // this patrol
  std::optional<std::pair<std::int64_t, std::string>> run_;  // its patrol run, if stored
  std::vector<std::string> calibration_keys_;  // by camera index
  std::vector<measure::PipelineCamera> cameras_;
  std::map<std::string, int> index_;
  measure::StationPipelineOptions options_;
  std::vector<measure::StationResult> results_;
};

class PipelineMeasurer : public StationMeasurer {
 public:
  PipelineMeasurer(const Config& config, Store* store)
      : store_(store),
        references_(store),
        appearance_(store),
        roll_(MakeRollLearner(config, store)) {
    policy_.Check();
    if (config.site.calibration_file.empty()) return;
    std::ifstream in(config.site.calibration_file);
    if (!in) {
      spdlog::warn("calibration file {} not readable: using the configured mount offsets",
                   config.site.calibration_file);
      return;
    }
    try {
      nlohmann::json j = nlohmann::json::parse(in);
      for (auto it = j.at("cameras").begin(); it != j.at("cameras").end(); ++it) {
        calibrations_[it.key()] = measure::CalibrationFromJson(
            it.value(), config.site.calibration_file + ": $.cameras." + it.key());
      }
    } catch (const std::exception& e) {
      spdlog::error("calibration file {}: {}: using the configured mount offsets",
                    config.site.calibration_file, e.what());
      calibrations_.clear();
    }
  }

  std::unique_ptr<PatrolMeasurement> Begin(const Config& config) override {
    return std::make_unique<PipelinePatrol>(config, calibrations_, roll_.get(), &references_,
                                            &appearance_, policy_, &previous_map_);
  }

  LearntCounts ForgetLearnt() override {
    roll_->Forget();
    LearntCounts n;
    if (store_ != nullptr) {
      const auto [refs, rolls] = store_->DeleteLearnt();
      n.references = refs;
      n.rolls = rolls;
    } else {
      n.references = references_.ClearMemory();
    }
    spdlog::info("reference keyframes ({}) and learnt rolls ({}) forgotten: the next patrol "
                 "builds them again",
                 n.references, n.rolls);
    return n;
  }

 private:
  static std::unique_ptr<RollLearner> MakeRollLearner(const Config& config, Store* store) {
    if (store == nullptr) return std::make_unique<RollLearner>(RollStatePath(config));
    return std::make_unique<RollLearner>(store, RollStatePath(config));
  }

  Store* store_;
  Calibrations calibrations_;
  ReferenceBook references_;
  AppearanceBook appearance_;
  ReferencePolicy policy_;
  std::unique_ptr<RollLearner> roll_;
  std::shared_ptr<measure::IceMap> previous_map_;  // the last patrol's raster (memory only)
};

}  // namespace

std::unique_ptr<StationMeasurer> MakePipelineMeasurer(const Config& config, Store* store) {
  return std::make_unique<PipelineMeasurer>(config, store);
}

}  // namespace icewatch::daemon
