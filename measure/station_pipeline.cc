#include "measure/station_pipeline.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "measure/patrol_plan.h"

namespace icewatch::measure {

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Pointing PointingOf(const ViewAngles& a) {
  return {RadToDeg(a.azimuth_rad), RadToDeg(a.depression_rad), RadToDeg(a.roll_rad)};
}

ViewAngles AnglesOf(const Pointing& p) {
  return {DegToRad(p.azimuth_deg), DegToRad(p.depression_deg), DegToRad(p.roll_deg)};
}

PinholeIntrinsics PinholeOf(const Intrinsics& k) { return {k.fx, k.fy, k.cx, k.cy}; }

// Distance from p to the ring's boundary.
double DistanceToRing(const Ring2& ring, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Eigen::Vector2d a = ring[j], d = ring[i] - ring[j];
    const double t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-12), 0.0, 1.0);
    best = std::min(best, (a + t * d - p).norm());
  }
  return best;
}

cv::Mat ToGray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

}  // namespace

const char* PipelineMethodName(PipelineMethod method) {
  switch (method) {
    case PipelineMethod::kMono: return "mono";
    case PipelineMethod::kStereo: return "stereo";
    case PipelineMethod::kStereoRefined: return "stereo-refined";
  }
  return "?";
}

std::optional<PipelineMethod> ParsePipelineMethod(const std::string& name) {
  if (name == "mono") return PipelineMethod::kMono;
  if (name == "stereo") return PipelineMethod::kStereo;
  if (name == "stereo-refined") return PipelineMethod::kStereoRefined;
  return std::nullopt;
}

void StationPipelineOptions::Check() const {
  segmentation.Check();
  edge.Check();
  mask_edge.Check();
  registration.Check();
  triangulation.Check();
  if (roi_step_px < 1 || roi_step_px > 32) {
    throw std::invalid_argument("StationPipelineOptions.roi_step_px: must be in 1..32, got " +
                                std::to_string(roi_step_px));
  }
  if (!(roi_erode_px >= 0.0)) {
    throw std::invalid_argument("StationPipelineOptions.roi_erode_px: must be >= 0");
  }
  if (!(max_depression_correction_deg > 0.0)) {
    throw std::invalid_argument("StationPipelineOptions.max_depression_correction_deg: must be > 0");
  }
  if (stereo_iterations < 1 || stereo_iterations > 10) {
    throw std::invalid_argument("StationPipelineOptions.stereo_iterations: must be in 1..10");
  }
}

void ReservoirMasks(const CameraView& view, const Ring2& shoreline, double surface_up_m,
                    int step_px, double land_margin_m, cv::Mat1b* roi, cv::Mat1b* land) {
  const int w = view.intrinsics.width, h = view.intrinsics.height;
  const int gw = (w + step_px - 1) / step_px, gh = (h + step_px - 1) / step_px;
  cv::Mat1b small_roi(gh, gw, static_cast<unsigned char>(0));
  cv::Mat1b small_land(gh, gw, static_cast<unsigned char>(0));
  for (int r = 0; r < gh; ++r) {
    for (int c = 0; c < gw; ++c) {
      const Eigen::Vector2d px(std::min(c * step_px + 0.5 * (step_px - 1), w - 1.0),
                               std::min(r * step_px + 0.5 * (step_px - 1), h - 1.0));
      const GroundHit hit = GroundPointFromPixel(view, px, surface_up_m);
      if (!hit.ok()) continue;
      const Eigen::Vector2d en = hit.point_in_enu.head<2>();
      if (PointInRing(shoreline, en)) {
        small_roi(r, c) = 255;
      } else if (land != nullptr && DistanceToRing(shoreline, en) > land_margin_m) {
        small_land(r, c) = 255;
      }
    }
  }
  if (roi != nullptr) cv::resize(small_roi, *roi, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
  if (land != nullptr) cv::resize(small_land, *land, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
}

StationResult ProcessStation(const std::string& station, const std::vector<StationFrame>& frames,
                             const std::vector<PipelineCamera>& cameras, const Ring2& shoreline,
                             double surface_up_m, const KeyframeStore* keyframes,
                             const StationPipelineOptions& options) {
  options.Check();
  StationResult out;
  out.station = station;
  for (const StationFrame& f : frames) {
    if (f.camera < 0 || f.camera >= static_cast<int>(cameras.size())) {
      throw std::invalid_argument("ProcessStation " + station + ": frame camera index " +
                                  std::to_string(f.camera) + " out of range");
    }
    if (f.image.empty() || f.image.type() != CV_8UC3) {
      throw std::invalid_argument("ProcessStation " + station + ": frame of camera " +
                                  cameras[f.camera].id + " must be a non-empty BGR image");
    }
    const PipelineCamera& cam = cameras[f.camera];
    StationCameraResult res;
    res.camera = f.camera;
    res.reported_view = ViewFromCalibration(cam.center_in_enu, cam.lens, cam.calibration,
                                            f.pan_deg, f.tilt_deg, f.zoom);
    res.view = res.reported_view;
    const cv::Mat gray = ToGray(f.image);

    auto t0 = std::chrono::steady_clock::now();
    if (options.method == PipelineMethod::kStereoRefined && keyframes != nullptr) {
      res.refinement = keyframes->Refine(station, cam.id, gray, PointingOf(res.view.angles),
                                         options.registration);
      if (res.refinement && res.refinement->accepted) {
        res.view.angles = AnglesOf(res.refinement->refined);
      }
    }
    out.timings.refinement_s += Seconds(t0);

    t0 = std::chrono::steady_clock::now();
    ReservoirMasks(res.view, shoreline, surface_up_m, options.roi_step_px, options.land_margin_m,
                   &res.roi, nullptr);
    if (options.roi_erode_px > 0.0) {
      const int k = static_cast<int>(std::ceil(options.roi_erode_px));
      cv::erode(res.roi, res.roi,
                cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * k + 1, 2 * k + 1)));
    }
    out.timings.roi_s += Seconds(t0);

    t0 = std::chrono::steady_clock::now();
    SegmentationResult seg = SegmentIce(f.image, res.roi, options.segmentation);
    if (options.refine_mask_edge && seg.stats.split) {
      seg.mask = RefineMaskEdge(f.image, seg.mask, options.mask_edge);
      seg.stats.ice_pixels = cv::countNonZero(seg.mask == kSegIce);
      seg.stats.water_pixels = cv::countNonZero(seg.mask == kSegWater);
    }
    res.mask = seg.mask;
    res.segmentation = seg.stats;
    out.timings.segmentation_s += Seconds(t0);

    t0 = std::chrono::steady_clock::now();
    res.edges = ExtractIceEdge(res.mask, gray, options.edge);
    out.timings.edge_s += Seconds(t0);
    out.cameras.push_back(std::move(res));
  }

  // Stereo: each camera's edge in the other's mask; the anchors correct the depression.
  if (options.method != PipelineMethod::kMono && out.cameras.size() >= 2) {
    const auto t0 = std::chrono::steady_clock::now();
    const double max_corr = DegToRad(options.max_depression_correction_deg);
    for (int it = 0; it < options.stereo_iterations; ++it) {
      std::vector<double> corrections(out.cameras.size(), 0.0);
      for (std::size_t a = 0; a < out.cameras.size(); ++a) {
        const std::size_t b = (a + 1) % out.cameras.size();
        StationCameraResult& ra = out.cameras[a];
        const StationCameraResult& rb = out.cameras[b];
        ra.triangulated = TriangulateEdge(ra.edges, ra.view, cameras[ra.camera].error, rb.view,
                                          cameras[rb.camera].error, rb.mask, surface_up_m,
                                          options.triangulation);
        if (ra.triangulated.correction_samples >= options.min_correction_samples &&
            std::abs(ra.triangulated.depression_correction_a_rad) <= max_corr) {
          corrections[a] = ra.triangulated.depression_correction_a_rad;
        }
      }
      for (std::size_t a = 0; a < out.cameras.size(); ++a) {
        // Half steps: both cameras move at once and each correction also shifts the other's
        // line of search.
        const double step = (it + 1 < options.stereo_iterations ? 0.5 : 1.0) * corrections[a];
        out.cameras[a].view.angles.depression_rad += step;
        out.cameras[a].depression_correction_deg += RadToDeg(step);
        out.cameras[a].correction_samples = out.cameras[a].triangulated.correction_samples;
      }
    }
    out.timings.correspondence_s += Seconds(t0);
  }
  return out;
}

std::optional<KeyframeStore::Keyframe> BuildKeyframe(const std::vector<StationFrame>& frames,
                                                     const PipelineCamera& camera,
                                                     const Ring2& shoreline, double surface_up_m,
                                                     const StationPipelineOptions& options) {
  if (frames.empty()) return std::nullopt;
  const StationFrame& f0 = frames.front();
  const CameraView v0 = ViewFromCalibration(camera.center_in_enu, camera.lens, camera.calibration,
                                            f0.pan_deg, f0.tilt_deg, f0.zoom);
  KeyframeStore::Keyframe key;
  key.gray = ToGray(f0.image);
  cv::Mat1b land;
  ReservoirMasks(v0, shoreline, surface_up_m, options.roi_step_px, options.land_margin_m, nullptr,
                 &land);
  key.land_mask = land;
  key.intrinsics = PinholeOf(v0.intrinsics);
  const Pointing p0 = PointingOf(v0.angles);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();  // (refined - reported) per frame, degrees
  int n = 1;                                      // frame 0: zero by construction
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const StationFrame& f = frames[k];
    const CameraView v = ViewFromCalibration(camera.center_in_enu, camera.lens,
                                             camera.calibration, f.pan_deg, f.tilt_deg, f.zoom);
    const ImageMotion motion = EstimateImageMotion(key.gray, ToGray(f.image), key.land_mask,
                                                   key.intrinsics, options.registration);
    const Pointing pk = PointingOf(v.angles);
    const PoseCorrection corr =
        MotionToPoseCorrection(motion, key.intrinsics, p0, pk, options.registration);
    if (!corr.accepted) continue;
    sum += Eigen::Vector3d(std::remainder(corr.refined.azimuth_deg - pk.azimuth_deg, 360.0),
                           corr.refined.depression_deg - pk.depression_deg,
                           corr.refined.roll_deg - pk.roll_deg);
    ++n;
  }
  const Eigen::Vector3d mean = sum / n;
  key.pointing = {p0.azimuth_deg - mean.x(), p0.depression_deg - mean.y(),
                  p0.roll_deg - mean.z()};
  return key;
}

IceMap MergePatrol(const std::vector<StationResult>& stations,
                   const std::vector<PipelineCamera>& cameras, const Ring2& shoreline,
                   double surface_up_m, const IceMapOptions& options) {
  std::vector<IceObservation> obs;
  std::vector<TriangulatedEdge> edges;
  for (const auto& st : stations) {
    for (const auto& c : st.cameras) {
      IceObservation o;
      o.view = c.view;  // already depression-corrected
      o.mask = c.mask;
      o.error = cameras[c.camera].error;
      obs.push_back(std::move(o));
      if (!c.triangulated.polylines.empty()) edges.push_back(c.triangulated);
    }
  }
  return BuildIceMap(shoreline, surface_up_m, obs, edges, options);
}

}  // namespace icewatch::measure
