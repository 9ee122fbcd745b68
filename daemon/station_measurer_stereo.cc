// measurement.method "stereo": the measure/ pipeline per station (ROI, segmentation, edge,
// stereo depression anchors), fused over the patrol on the BEV ice map.
#include <spdlog/spdlog.h>

#include <fstream>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "daemon/station_measurer.h"
#include "daemon/station_planner.h"
#include "measure/calibration.h"
#include "measure/roll_selfcal.h"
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

// Each camera's roll learnt from the patrols' stereo anchors (measure/roll_selfcal: the GCP
// calibration's roll is the weak part of the pose). A patrol's measurement gets the roll learnt
// so far; its own fit (six re-runs of every station's stereo step) runs on a thread after the
// measurement, for the next patrol, so the patrol does not wait for it.
class RollLearner {
 public:
  ~RollLearner() { Wait(); }
  void Apply(const std::vector<measure::PipelineCamera>& cameras, double surface_up_m,
             const measure::StationPipelineOptions& options,
             std::vector<measure::StationResult>* stations) {
    Wait();
    Reset(cameras);
    const int n = measure::ApplyLearntRoll(cameras, surface_up_m, options, state_, stations);
    if (n > 0) spdlog::debug("roll self-calibration: learnt roll applied to {} camera(s)", n);
  }
  // `stations` as measured (before Apply).
  void Learn(std::vector<measure::PipelineCamera> cameras, double surface_up_m,
             measure::StationPipelineOptions options,
             std::vector<measure::StationResult> stations) {
    Wait();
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
      } catch (const std::exception& e) {
        spdlog::error("roll self-calibration failed: {}", e.what());
      }
    });
  }

 private:
  void Wait() {
    if (worker_.joinable()) worker_.join();
  }
  // The state is by camera index: a different camera list starts over.
  void Reset(const std::vector<measure::PipelineCamera>& cameras) {
    std::vector<std::string> ids;
    ids.reserve(cameras.size());
    for (const auto& c : cameras) ids.push_back(c.id);
    if (ids != ids_) state_ = {};
    ids_ = std::move(ids);
  }
  measure::RollSelfCalState state_;  // only the worker or (after Wait) the caller touches it
  std::vector<std::string> ids_;
  std::thread worker_;
};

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
      index_[c.id] = static_cast<int>(cameras_.size());
      cameras_.push_back(pc);
    }
    options_.method = measure::PipelineMethod::kStereo;  // no reference keyframes stored yet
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
  explicit PipelineMeasurer(const Config& config) {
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
