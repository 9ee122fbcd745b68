#include "measure/station_pipeline.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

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
    const Eigen::Vector2d& a = ring[j];
    const Eigen::Vector2d d = ring[i] - ring[j];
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
    case PipelineMethod::kMono:
      return "mono";
    case PipelineMethod::kStereo:
      return "stereo";
    case PipelineMethod::kStereoRefined:
      return "stereo-refined";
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
  shoreline_fit.Check();
  marker_anchor_options.Check();
  if (roi_step_px < 1 || roi_step_px > 32) {
    throw std::invalid_argument("StationPipelineOptions.roi_step_px: must be in 1..32, got " +
                                std::to_string(roi_step_px));
  }
  if (!(roi_erode_px >= 0.0)) {
    throw std::invalid_argument("StationPipelineOptions.roi_erode_px: must be >= 0");
  }
  if (!(keyframe_land_margin_deg >= 0.0 && keyframe_land_margin_deg <= 5.0)) {
    throw std::invalid_argument(
        "StationPipelineOptions.keyframe_land_margin_deg: must be in 0..5, got " +
        std::to_string(keyframe_land_margin_deg));
  }
  if (!(keyframe_fit_max_rms_px >= 0.0)) {
    throw std::invalid_argument(
        "StationPipelineOptions.keyframe_fit_max_rms_px: must be >= 0, got " +
        std::to_string(keyframe_fit_max_rms_px));
  }
  if (!(max_depression_correction_deg > 0.0)) {
    throw std::invalid_argument(
        "StationPipelineOptions.max_depression_correction_deg: must be > 0");
  }
  if (stereo_iterations < 1 || stereo_iterations > 10) {
    throw std::invalid_argument("StationPipelineOptions.stereo_iterations: must be in 1..10");
  }
}

void ReservoirMasks(const CameraView& view, const Ring2& shoreline, double surface_up_m,
                    int step_px, double land_margin_m, cv::Mat1b* roi, cv::Mat1b* land) {
  const int w = view.intrinsics.width, h = view.intrinsics.height;
  const int gw = (w + step_px - 1) / step_px, gh = (h + step_px - 1) / step_px;
  // Grid codes: 0 neither, 1 reservoir, 2 land.
  cv::Mat1b grid(gh, gw, static_cast<unsigned char>(0));
  const Eigen::Matrix3d enu_from_cam = view.EnuFromCamRotation();  // once, not per ray
  // Ground point of grid node (r, c); false above the horizon.
  auto ground = [&](int r, int c, Eigen::Vector2d* en) {
    const Eigen::Vector2d px(std::min(c * step_px + 0.5 * (step_px - 1), w - 1.0),
                             std::min(r * step_px + 0.5 * (step_px - 1), h - 1.0));
    const Eigen::Vector3d ray = (enu_from_cam * CamRayFromPixel(view.intrinsics, px)).normalized();
    const GroundHit hit = IntersectSurface(view.center_in_enu, ray, surface_up_m);
    if (!hit.ok()) return false;
    *en = hit.point_in_enu.head<2>();
    return true;
  };
  // Code of a ground point and its distance (m) to the nearest class boundary (the shoreline,
  // or for land also the margin line).
  auto classify = [&](const Eigen::Vector2d& en, double* clearance) -> unsigned char {
    const bool inside = PointInRing(shoreline, en);
    if (inside && clearance == nullptr) return 1;
    const double d = (land != nullptr || clearance != nullptr) ? DistanceToRing(shoreline, en) : 0;
    if (clearance != nullptr)
      *clearance = inside || land == nullptr ? d : std::min(d, std::abs(d - land_margin_m));
    if (inside) return 1;
    return land != nullptr && d > land_margin_m ? 2 : 0;
  };
  // Why blocks: ray-casting and testing every node cost ~15 ms per 1080p frame. A block of
  // nodes whose corners share a code and lie farther from any class boundary than 1.5x the
  // block's ground diameter is that code throughout (its ground image lies within that
  // diameter of each corner; the 1.5 covers lens distortion bowing the block's sides), so only
  // blocks near the shoreline are split further (`fill`), and only nodes next to it are cast.
  constexpr int kBlock = 8;
  const int bw = (gw - 1 + kBlock - 1) / kBlock, bh = (gh - 1 + kBlock - 1) / kBlock;
  struct Corner {
    bool hit = false;
    Eigen::Vector2d en = Eigen::Vector2d::Zero();
    unsigned char code = 0;
    double clearance = 0;
  };
  std::vector<Corner> corners(static_cast<std::size_t>(bw + 1) * (bh + 1));
  for (int j = 0; j <= bh; ++j) {
    for (int i = 0; i <= bw; ++i) {
      Corner& k = corners[static_cast<std::size_t>(j) * (bw + 1) + i];
      k.hit = ground(std::min(j * kBlock, gh - 1), std::min(i * kBlock, gw - 1), &k.en);
      if (k.hit) k.code = classify(k.en, &k.clearance);
    }
  }
  auto cast_all = [&](int r0, int c0, int r1, int c1) {
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) {
        Eigen::Vector2d en;
        grid(r, c) = ground(r, c, &en) ? classify(en, nullptr) : 0;
      }
    }
  };
  auto corner_at = [&](int r, int c) {
    Corner k;
    k.hit = ground(r, c, &k.en);
    if (k.hit) k.code = classify(k.en, &k.clearance);
    return k;
  };
  // Nodes [r0, r1] x [c0, c1] with their four corners (top-left, top-right, bottom-left,
  // bottom-right): filled with the corners' code when the rule above proves it, else split in
  // four, down to a few nodes that are cast one by one. Splitting casts only the nodes near the
  // shoreline, not whole blocks. A block with a corner above the horizon is cast whole.
  auto fill = [&](auto&& self, int r0, int c0, int r1, int c1, const Corner* const q[4]) -> void {
    bool uniform = true;
    double diameter = 0, clearance = 1e300;
    for (int a = 0; a < 4 && uniform; ++a) {
      uniform = q[a]->hit && q[a]->code == q[0]->code;
      clearance = std::min(clearance, q[a]->clearance);
      for (int b = 0; b < a && uniform; ++b) {
        diameter = std::max(diameter, (q[a]->en - q[b]->en).norm());
      }
    }
    if (uniform && clearance > 1.5 * diameter) {
      for (int r = r0; r <= r1; ++r) {
        std::memset(grid.ptr(r) + c0, q[0]->code, static_cast<std::size_t>(c1) - c0 + 1);
      }
      return;
    }
    const bool all_hit = q[0]->hit && q[1]->hit && q[2]->hit && q[3]->hit;
    if (!all_hit || r1 - r0 <= 2 || c1 - c0 <= 2) {
      cast_all(r0, c0, r1, c1);
      return;
    }
    const int rm = (r0 + r1) / 2, cm = (c0 + c1) / 2;
    const Corner top = corner_at(r0, cm), left = corner_at(rm, c0), mid = corner_at(rm, cm);
    const Corner right = corner_at(rm, c1), bottom = corner_at(r1, cm);
    const Corner* const tl[4] = {q[0], &top, &left, &mid};
    const Corner* const tr[4] = {&top, q[1], &mid, &right};
    const Corner* const bl[4] = {&left, &mid, q[2], &bottom};
    const Corner* const br[4] = {&mid, &right, &bottom, q[3]};
    self(self, r0, c0, rm, cm, tl);
    self(self, r0, cm, rm, c1, tr);
    self(self, rm, c0, r1, cm, bl);
    self(self, rm, cm, r1, c1, br);
  };
  if (bw == 0 || bh == 0) {
    cast_all(0, 0, gh - 1, gw - 1);  // too small a grid for four corners
  } else {
    for (int j = 0; j < bh; ++j) {
      for (int i = 0; i < bw; ++i) {
        const int r1 = std::min((j + 1) * kBlock, gh - 1), c1 = std::min((i + 1) * kBlock, gw - 1);
        const std::size_t k0 = static_cast<std::size_t>(j) * (bw + 1) + i;
        const Corner* const q[4] = {&corners[k0], &corners[k0 + 1], &corners[k0 + bw + 1],
                                    &corners[k0 + bw + 2]};
        fill(fill, j * kBlock, i * kBlock, r1, c1, q);
      }
    }
  }
  // Nearest-neighbour upsampling with cv::resize's source index (floor(x * gw / w)), row by row:
  // each output row is a copy of one expanded grid row.
  auto upsample = [&](unsigned char code, cv::Mat1b* out) {
    out->create(h, w);
    const double ifx = 1.0 / (static_cast<double>(w) / gw);
    const double ify = 1.0 / (static_cast<double>(h) / gh);
    std::vector<int> src_col(static_cast<std::size_t>(w));
    for (int x = 0; x < w; ++x) src_col[x] = std::min(cvFloor(x * ifx), gw - 1);
    int expanded = -1;
    for (int y = 0; y < h; ++y) {
      const int sy = std::min(cvFloor(y * ify), gh - 1);
      unsigned char* o = out->ptr(y);
      if (sy == expanded) {
        std::memcpy(o, out->ptr(y - 1), static_cast<std::size_t>(w));
        continue;
      }
      const unsigned char* g = grid.ptr(sy);
      for (int x = 0; x < w; ++x) o[x] = g[src_col[x]] == code ? 255 : 0;
      expanded = sy;
    }
  };
  if (roi != nullptr) upsample(1, roi);
  if (land != nullptr) upsample(2, land);
}

ViewErrorModel ErrorOf(const PipelineCamera& camera, const StationCameraResult& view) {
  ViewErrorModel e = camera.error;
  if (view.absolute_depression_sigma_deg > 0.0) {
    e.depression_deg = std::min(e.depression_deg, view.absolute_depression_sigma_deg);
  }
  return e;
}

void CorrectDepressionFromStereo(const std::vector<PipelineCamera>& cameras, double surface_up_m,
                                 const StationPipelineOptions& options, StationResult* station) {
  if (station->cameras.size() < 2) return;
  const double max_corr = DegToRad(options.max_depression_correction_deg);
  for (StationCameraResult& c : station->cameras) {
    // Start over from the refined pose (a re-run after a roll correction, for instance).
    c.view.angles.depression_rad -= DegToRad(c.depression_correction_deg);
    c.depression_correction_deg = 0.0;
    c.correction_samples = 0;
  }
  // Each camera's mask indicator once: the views change between rounds, the masks do not.
  std::vector<MaskIndicator> indicators;
  indicators.reserve(station->cameras.size());
  for (const StationCameraResult& c : station->cameras) {
    indicators.emplace_back(MaskOf(c), options.triangulation);
  }
  for (int it = 0; it < options.stereo_iterations; ++it) {
    std::vector<double> corrections(station->cameras.size(), 0.0);
    for (std::size_t a = 0; a < station->cameras.size(); ++a) {
      const std::size_t b = (a + 1) % station->cameras.size();
      StationCameraResult& ra = station->cameras[a];
      const StationCameraResult& rb = station->cameras[b];
      ra.triangulated = TriangulateEdge(ra.edges, ra.view, ErrorOf(cameras[ra.camera], ra), rb.view,
                                        ErrorOf(cameras[rb.camera], rb), indicators[b],
                                        surface_up_m, options.triangulation);
      // An absolute pose is better than the anchors (bench/ACCURACY_NOTES.md finding 16).
      if (ra.absolute_depression_sigma_deg <= 0.0 &&
          ra.triangulated.correction_samples >= options.min_correction_samples &&
          std::abs(ra.triangulated.depression_correction_a_rad) <= max_corr) {
        corrections[a] = ra.triangulated.depression_correction_a_rad;
      }
    }
    for (std::size_t a = 0; a < station->cameras.size(); ++a) {
      // Half steps: both cameras move at once and each correction also shifts the other's
      // line of search.
      const double step = (it + 1 < options.stereo_iterations ? 0.5 : 1.0) * corrections[a];
      StationCameraResult& c = station->cameras[a];
      c.view.angles.depression_rad += step;
      c.depression_correction_deg += RadToDeg(step);
      c.correction_samples = c.triangulated.correction_samples;
    }
  }
}

namespace {

// One camera's frame of a station: refinement, ROI, segmentation, edge (no stereo).
void ProcessFrame(const std::string& station, const StationFrame& f, const PipelineCamera& cam,
                  const Ring2& shoreline, double surface_up_m, const KeyframeStore* keyframes,
                  const AppearanceReference* appearance, const StationPipelineOptions& options,
                  StationCameraResult* result, StationTimings* timing) {
  StationCameraResult& res = *result;
  res.camera = f.camera;
  res.reported_view = ViewFromCalibration(cam.center_in_enu, cam.lens, cam.calibration, f.pan_deg,
                                          f.tilt_deg, f.zoom);
  res.view = res.reported_view;
  const cv::Mat gray = ToGray(f.image);

  auto t0 = std::chrono::steady_clock::now();
  if (options.method == PipelineMethod::kStereoRefined && keyframes != nullptr) {
    res.refinement =
        keyframes->Refine(station, cam.id, gray, PointingOf(res.view.angles), options.registration);
    if (res.refinement && res.refinement->accepted) {
      res.view.angles = AnglesOf(res.refinement->refined);
      const KeyframeStore::Keyframe* key = keyframes->Find(station, cam.id);
      if (key != nullptr) res.absolute_depression_sigma_deg = key->absolute_depression_sigma_deg;
    }
  }
  const bool refined = res.refinement && res.refinement->accepted;
  if (options.method == PipelineMethod::kStereoRefined && options.unregistered_from_keyframe &&
      !refined && keyframes != nullptr) {
    const KeyframeStore::Keyframe* key = keyframes->Find(station, cam.id);
    if (key != nullptr && key->reported_pointing) {
      const Pointing& k = key->pointing;
      const Pointing& r = *key->reported_pointing;
      res.view.angles.azimuth_rad += DegToRad(std::remainder(k.azimuth_deg - r.azimuth_deg, 360.0));
      res.view.angles.depression_rad += DegToRad(k.depression_deg - r.depression_deg);
      res.view.angles.roll_rad += DegToRad(k.roll_deg - r.roll_deg);
    }
  }
  if (options.method == PipelineMethod::kStereoRefined && options.frame_shoreline_fit && !refined) {
    ShorelineFitOptions fit_options = options.shoreline_fit;
    fit_options.azimuth_prior_deg = options.frame_azimuth_prior_deg;
    res.shoreline_fit = FitViewToShoreline(f.image, res.view, shoreline, surface_up_m, fit_options);
    if (res.shoreline_fit->accepted) {
      res.view.angles = res.shoreline_fit->angles;
      res.absolute_depression_sigma_deg =
          std::max(res.shoreline_fit->sigma_deg[1], options.frame_absolute_depression_sigma_deg);
    }
  }
  if (options.method == PipelineMethod::kStereoRefined && options.marker_anchor && !refined &&
      !cam.markers.empty()) {
    res.marker_anchor =
        AnchorViewToMarkers(f.image, res.view, cam.markers, options.marker_anchor_options);
    if (res.marker_anchor->accepted) {
      res.view.angles = res.marker_anchor->angles;
      res.absolute_depression_sigma_deg =
          std::max(res.marker_anchor->sigma_deg[1], options.frame_absolute_depression_sigma_deg);
    }
  }
  timing->refinement_s += Seconds(t0);

  t0 = std::chrono::steady_clock::now();
  ReservoirMasks(res.view, shoreline, surface_up_m, options.roi_step_px, options.land_margin_m,
                 &res.roi, nullptr);
  if (options.roi_erode_px > 0.0) {
    const int k = static_cast<int>(std::ceil(options.roi_erode_px));
    cv::erode(res.roi, res.roi,
              cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * k + 1, 2 * k + 1)));
  }
  timing->roi_s += Seconds(t0);

  t0 = std::chrono::steady_clock::now();
  SegmentationResult seg = SegmentIce(f.image, res.roi, options.segmentation, appearance);
  if (options.refine_mask_edge && seg.stats.split) {
    seg.mask = RefineMaskEdge(f.image, seg.mask, options.mask_edge);
    seg.stats.ice_pixels = cv::countNonZero(seg.mask == kSegIce);
    seg.stats.water_pixels = cv::countNonZero(seg.mask == kSegWater);
  }
  res.mask = seg.mask;
  res.segmentation = seg.stats;
  timing->segmentation_s += Seconds(t0);

  t0 = std::chrono::steady_clock::now();
  res.edges = ExtractIceEdge(res.mask, gray, options.edge);
  timing->edge_s += Seconds(t0);
}

}  // namespace

StationResult ProcessStation(const std::string& station, const std::vector<StationFrame>& frames,
                             const std::vector<PipelineCamera>& cameras, const Ring2& shoreline,
                             double surface_up_m, const KeyframeStore* keyframes,
                             const StationPipelineOptions& options,
                             const AppearanceStore* appearance) {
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
  }
  // The cameras' frames are independent until the stereo step: one per thread when OpenCV has
  // threads (the daemon's last station of a patrol is waited for), in order otherwise.
  std::vector<StationCameraResult> results(frames.size());
  std::vector<StationTimings> timings(frames.size());
  std::vector<std::exception_ptr> errors(frames.size());
  cv::parallel_for_(
      cv::Range(0, static_cast<int>(frames.size())),
      [&](const cv::Range& range) {
        for (int k = range.start; k < range.end; ++k) {
          try {
            const PipelineCamera& cam = cameras[frames[k].camera];
            const AppearanceReference* reference =
                appearance != nullptr ? appearance->Find(station, cam.id) : nullptr;
            ProcessFrame(station, frames[k], cam, shoreline, surface_up_m, keyframes, reference,
                         options, &results[k], &timings[k]);
          } catch (...) {
            errors[k] = std::current_exception();
          }
        }
      },
      static_cast<double>(frames.size()));
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (errors[k]) std::rethrow_exception(errors[k]);
    out.timings.refinement_s += timings[k].refinement_s;
    out.timings.roi_s += timings[k].roi_s;
    out.timings.segmentation_s += timings[k].segmentation_s;
    out.timings.edge_s += timings[k].edge_s;
    out.cameras.push_back(std::move(results[k]));
  }

  if (options.method != PipelineMethod::kMono) {
    const auto t0 = std::chrono::steady_clock::now();
    CorrectDepressionFromStereo(cameras, surface_up_m, options, &out);
    out.timings.correspondence_s += Seconds(t0);
  }
  return out;
}

std::optional<KeyframeStore::Keyframe> BuildKeyframe(const std::vector<StationFrame>& frames,
                                                     const PipelineCamera& camera,
                                                     const Ring2& shoreline, double surface_up_m,
                                                     const StationPipelineOptions& options,
                                                     ShorelineFitResult* fit,
                                                     MarkerAnchorResult* anchor) {
  if (frames.empty()) return std::nullopt;
  const StationFrame& f0 = frames.front();
  const CameraView v0 = ViewFromCalibration(camera.center_in_enu, camera.lens, camera.calibration,
                                            f0.pan_deg, f0.tilt_deg, f0.zoom);
  KeyframeStore::Keyframe key;
  key.gray = ToGray(f0.image);
  cv::Mat1b land;
  ReservoirMasks(v0, shoreline, surface_up_m, options.roi_step_px, options.land_margin_m, nullptr,
                 &land);
  const double margin_px = DegToRad(options.keyframe_land_margin_deg) * v0.intrinsics.fy;
  if (margin_px >= 1.0 && cv::countNonZero(land) > 0) {
    // Land at least margin_px from every non-land pixel (the frame's border is not one).
    cv::Mat1f dist;
    cv::distanceTransform(land, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    land = dist > margin_px;
  }
  key.land_mask = land;
  key.intrinsics = PinholeOf(v0.intrinsics);
  const Pointing p0 = PointingOf(v0.angles);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();  // (refined - reported) per frame, degrees
  int n = 1;                                      // frame 0: zero by construction
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const StationFrame& f = frames[k];
    const CameraView v = ViewFromCalibration(camera.center_in_enu, camera.lens, camera.calibration,
                                             f.pan_deg, f.tilt_deg, f.zoom);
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
  key.pointing = {p0.azimuth_deg - mean.x(), p0.depression_deg - mean.y(), p0.roll_deg - mean.z()};
  // The captures' mean reported pose: a later fit's correction from it is the calibration's error
  // at this pose (with the captures' noise averaged), not capture 0's own per-move noise.
  key.reported_pointing = key.pointing;
  if (options.keyframe_shoreline_fit) {
    CameraView v = v0;
    v.angles = AnglesOf(key.pointing);
    ShorelineFitResult r =
        FitViewToShoreline(f0.image, v, shoreline, surface_up_m, options.shoreline_fit);
    if (r.accepted && options.keyframe_fit_max_rms_px > 0.0 &&
        r.rms_px > options.keyframe_fit_max_rms_px) {
      r.accepted = false;
      r.reason = "rms " + std::to_string(r.rms_px) + " px > keyframe_fit_max_rms_px " +
                 std::to_string(options.keyframe_fit_max_rms_px);
      r.angles = v.angles;
    }
    if (r.accepted) {
      key.pointing = PointingOf(r.angles);
      key.absolute_depression_sigma_deg =
          std::max(r.sigma_deg[1], options.absolute_depression_sigma_deg);
    }
    if (fit != nullptr) *fit = r;
  }
  if (options.marker_anchor && !camera.markers.empty()) {
    CameraView v = v0;
    v.angles = AnglesOf(key.pointing);
    const MarkerAnchorResult a =
        AnchorViewToMarkers(f0.image, v, camera.markers, options.marker_anchor_options);
    if (a.accepted) {
      key.pointing = PointingOf(a.angles);
      key.absolute_depression_sigma_deg =
          std::max(a.sigma_deg[1], options.absolute_depression_sigma_deg);
    }
    if (anchor != nullptr) *anchor = a;
  }
  return key;
}

void RecordOpenWater(const StationResult& station, const std::vector<PipelineCamera>& cameras,
                     AppearanceStore* appearance) {
  for (const StationCameraResult& c : station.cameras) {
    if (c.camera < 0 || c.camera >= static_cast<int>(cameras.size())) continue;
    appearance->AddOpenWater(station.station, cameras[c.camera].id, c.segmentation.surface);
  }
}

void PackMasks(StationResult* station) {
  for (StationCameraResult& c : station->cameras) {
    if (c.mask.empty()) continue;
    c.packed_mask = std::make_shared<const RunLengthMask>(c.mask);
    c.mask.release();
  }
}

cv::Mat1b MaskOf(const StationCameraResult& camera) {
  if (!camera.mask.empty() || !camera.packed_mask) return camera.mask;
  return camera.packed_mask->Decode();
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
      o.packed_mask = c.packed_mask;  // BuildIceMap decodes one view at a time
      o.error = ErrorOf(cameras[c.camera], c);
      o.single_class = !c.segmentation.split;
      obs.push_back(std::move(o));
      if (!c.triangulated.polylines.empty()) edges.push_back(c.triangulated);
    }
  }
  return BuildIceMap(shoreline, surface_up_m, obs, edges, options);
}

}  // namespace icewatch::measure
