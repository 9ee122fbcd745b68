// measurement.method "stereo": the measure/ pipeline per station (each frame's pose fitted to
// the surveyed shoreline, ROI, segmentation, edge, stereo triangulation), fused over the patrol
// on the BEV ice map.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgproc.hpp>

#include "daemon/roll_learner.h"
#include "daemon/station_measurer.h"
#include "daemon/station_planner.h"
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
  PipelinePatrol(const Config& config, const Calibrations& calibrations, RollLearner* roll)
      : config_(config), roll_(roll) {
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
      cameras_.push_back(pc);
    }
    // Refined without keyframes (none stored yet): each frame's own shoreline fit makes its pose
    // absolute (measure/shoreline_fit.h); a frame whose fit fails keeps its reported pose and
    // the stereo anchors' depression correction.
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
    try {
      results_.push_back(measure::ProcessStation(st.station, frames, cameras_,
                                                 config_.site.shoreline_enu,
                                                 config_.site.surface_up_m, nullptr, options_));
    } catch (const std::exception& e) {
      spdlog::error("station {}: measurement failed: {}", st.station, e.what());
      return out;
    }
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
                        {"depression_correction_deg", r.depression_correction_deg}};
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
    std::vector<measure::StationResult> as_measured = results_;  // the images are shared
    roll_->Apply(cameras_, config_.site.surface_up_m, options_, &results_);
    measure::IceMap map = measure::MergePatrol(results_, cameras_, config_.site.shoreline_enu,
                                               config_.site.surface_up_m);
    roll_->Learn(cameras_, config_.site.surface_up_m, options_, std::move(as_measured));
    m.area_m2 = map.ice_area_m2;
    m.area_sigma_m2 = map.area_sigma_m2;
    m.ice_fraction = map.ice_fraction;
    m.coverage = map.coverage;
    m.polygons = map.ice_polygons;
    return m;
  }

 private:
  const Config& config_;
  RollLearner* roll_;
  std::vector<measure::PipelineCamera> cameras_;
  std::map<std::string, int> index_;
  measure::StationPipelineOptions options_;
  std::vector<measure::StationResult> results_;
};

class PipelineMeasurer : public StationMeasurer {
 public:
  explicit PipelineMeasurer(const Config& config) : roll_(RollStatePath(config)) {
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
    return std::make_unique<PipelinePatrol>(config, calibrations_, &roll_);
  }

 private:
  Calibrations calibrations_;
  RollLearner roll_;
};

}  // namespace

std::unique_ptr<StationMeasurer> MakePipelineMeasurer(const Config& config) {
  return std::make_unique<PipelineMeasurer>(config);
}

}  // namespace icewatch::daemon
