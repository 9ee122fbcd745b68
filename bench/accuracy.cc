#include "bench/accuracy.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>

#include "bench/site_knowledge.h"
#include "measure/roll_selfcal.h"
#include "measure/stereo.h"

namespace icewatch::bench {

namespace {

using measure::Ring2;

double WallSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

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

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-12), 0.0, 1.0);
  return (a + t * d - p).norm();
}

// The truth polygons' edge segment nearest to p (brute force: scorer diagnostics only).
struct NearestSegment {
  double distance = 1e9;
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::UnitX();  // ring order
};
NearestSegment NearestTruthSegment(const Eigen::Vector2d& p,
                                   const std::vector<sim::Polygon>& polygons) {
  NearestSegment best;
  for (const auto& poly : polygons) {
    for (const auto& ring : poly) {
      for (std::size_t i = 0; i < ring.size(); ++i) {
        const Eigen::Vector2d& b = ring[(i + 1) % ring.size()];
        const double d = SegmentDistance(p, ring[i], b);
        if (d < best.distance) best = {d, ring[i], b};
      }
    }
  }
  return best;
}

struct TruthSample {
  Eigen::Vector2d p;
  Eigen::Vector2d normal;
};

std::vector<TruthSample> SampleTruthEdge(const std::vector<sim::Polygon>& truth,
                                         const Ring2& shoreline, double step_m,
                                         double shore_exclusion_m) {
  std::vector<TruthSample> out;
  for (const auto& poly : truth) {
    for (const auto& ring : poly) {
      for (std::size_t i = 0; i < ring.size(); ++i) {
        const Eigen::Vector2d& a = ring[i];
        const Eigen::Vector2d& b = ring[(i + 1) % ring.size()];
        const double len = (b - a).norm();
        if (len <= 0.0) continue;
        const Eigen::Vector2d t = (b - a) / len;
        for (double s = 0.5 * std::fmod(len, step_m); s < len; s += step_m) {
          const Eigen::Vector2d p = a + s * t;
          if (!measure::PointInRing(shoreline, p)) continue;
          if (DistanceToRing(shoreline, p) <= shore_exclusion_m) continue;
          out.push_back({p, Eigen::Vector2d(-t.y(), t.x())});
        }
      }
    }
  }
  return out;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(idx);
  const double f = idx - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// Per-axis 1-sigma pointing noise of one frame from the scenario's error fields (scorer only).
double PointingSigmaRad(const sim::ScenarioCamera& c) {
  const double s2 = c.ptz.repeatability_deg * c.ptz.repeatability_deg +
                    0.25 * c.ptz.backlash_deg * c.ptz.backlash_deg +
                    0.5 * c.wind.jitter_deg * c.wind.jitter_deg;
  return std::sqrt(s2) * M_PI / 180.0;
}

// Segmentation against the renderer's truth mask inside the pipeline's ROI (diagnostics).
// Shares are of the ROI's pixels.
struct SegVsTruth {
  double ice_iou = 0.0, truth_ice_share = 0.0, missed_ice = 0.0, false_ice = 0.0,
         undecided = 0.0, roi_on_land = 0.0;
};
SegVsTruth CompareSegmentation(const cv::Mat1b& mask, const cv::Mat1b& roi,
                               const cv::Mat& truth) {
  SegVsTruth out;
  if (truth.empty() || mask.empty() || roi.empty()) return out;
  long n = 0, inter = 0, uni = 0, t_ice = 0, missed = 0, false_ice = 0, und = 0, land = 0;
  for (int r = 0; r < mask.rows; ++r) {
    const unsigned char* m = mask.ptr<unsigned char>(r);
    const unsigned char* q = roi.ptr<unsigned char>(r);
    const unsigned char* t = truth.ptr<unsigned char>(r);
    for (int c = 0; c < mask.cols; ++c) {
      if (q[c] == 0) continue;
      ++n;
      const bool ti = t[c] == sim::kMaskIce, mi = m[c] == measure::kSegIce;
      t_ice += ti;
      inter += ti && mi;
      uni += ti || mi;
      missed += ti && m[c] == measure::kSegWater;
      false_ice += mi && t[c] == sim::kMaskWater;
      und += m[c] != measure::kSegIce && m[c] != measure::kSegWater;
      land += t[c] == sim::kMaskLand || t[c] == sim::kMaskSky;
    }
  }
  if (n == 0) return out;
  out.ice_iou = uni > 0 ? static_cast<double>(inter) / uni : 1.0;
  out.truth_ice_share = static_cast<double>(t_ice) / n;
  out.missed_ice = static_cast<double>(missed) / n;
  out.false_ice = static_cast<double>(false_ice) / n;
  out.undecided = static_cast<double>(und) / n;
  out.roi_on_land = static_cast<double>(land) / n;
  return out;
}

// The true camera (truth pointing and intrinsics) at the place of a measured view.
measure::CameraView TrueViewLike(const measure::CameraView& view,
                                 const sim::ScenarioCamera& truth_cam,
                                 const sim::TruePointing& truth) {
  const sim::TrueIntrinsics kt = sim::TrueIntrinsicsAt(truth_cam, truth.zoom);
  measure::CameraView tv;
  tv.center_in_enu = view.center_in_enu;
  tv.angles = {measure::DegToRad(truth.azimuth_deg), measure::DegToRad(truth.depression_deg),
               measure::DegToRad(truth.roll_deg)};
  tv.intrinsics = view.intrinsics;
  tv.intrinsics.fx = tv.intrinsics.fy = kt.f_px;
  tv.intrinsics.cx = kt.cx;
  tv.intrinsics.cy = kt.cy;
  tv.intrinsics.k1 = kt.k1;
  tv.intrinsics.k2 = kt.k2;
  return tv;
}

// Mean depression and bearing errors (deg) of a view against the true camera over a pixel grid
// on the surface; NaN if no pixel of the grid reaches it.
Eigen::Vector2d MeanGroundAngleError(const measure::CameraView& view,
                                     const measure::CameraView& truth_view, double surface_up_m) {
  const double h = view.center_in_enu.z() - surface_up_m;
  const Eigen::Vector2d foot = view.center_in_enu.head<2>();
  double dep_sum = 0.0, bearing_sum = 0.0;
  int n = 0;
  for (int v = 16; v < view.intrinsics.height; v += 64) {
    for (int u = 16; u < view.intrinsics.width; u += 64) {
      const Eigen::Vector2d px(u, v);
      const auto hp = measure::IntersectSurface(view.center_in_enu,
                                                measure::EnuRayFromPixel(view, px), surface_up_m);
      const auto ht = measure::IntersectSurface(
          truth_view.center_in_enu, measure::EnuRayFromPixel(truth_view, px), surface_up_m);
      if (!hp.ok() || !ht.ok()) continue;
      const Eigen::Vector2d gp = hp.point_in_enu.head<2>() - foot;
      const Eigen::Vector2d gt = ht.point_in_enu.head<2>() - foot;
      dep_sum += std::atan2(h, gp.norm()) - std::atan2(h, gt.norm());
      bearing_sum +=
          std::remainder(std::atan2(gp.x(), gp.y()) - std::atan2(gt.x(), gt.y()), 2 * M_PI);
      ++n;
    }
  }
  if (n == 0) return Eigen::Vector2d::Constant(std::nan(""));
  return Eigen::Vector2d(measure::RadToDeg(dep_sum / n), measure::RadToDeg(bearing_sum / n));
}

// " (gcp-3, correction az/dep ... deg, rms ... px)" for an accepted marker anchor.
std::string AnchorDetail(const measure::MarkerAnchorResult& a) {
  if (!a.accepted) return "";
  std::string ids;
  for (const auto& id : a.gcp_ids) ids += (ids.empty() ? "" : "+") + id;
  char buf[160];
  std::snprintf(buf, sizeof buf, " (%s, correction %+.4f/%+.4f deg, rms %.2f px)", ids.c_str(),
                a.correction_deg[0], a.correction_deg[1], a.rms_px);
  return buf;
}

// Scorer diagnostics: a keyframe's shoreline fit and its depression error before and after.
void PrintKeyframeFit(const std::string& name, const measure::ShorelineFitResult& fit,
                      const measure::MarkerAnchorResult& anchor,
                      const measure::KeyframeStore::Keyframe& key,
                      const measure::PipelineCamera& camera, const measure::StationFrame& frame,
                      const sim::ScenarioCamera& truth_cam, const sim::TruePointing& truth,
                      double surface_up_m) {
  measure::CameraView after =
      measure::ViewFromCalibration(camera.center_in_enu, camera.lens, camera.calibration,
                                   frame.pan_deg, frame.tilt_deg, frame.zoom);
  after.angles = {measure::DegToRad(key.pointing.azimuth_deg),
                  measure::DegToRad(key.pointing.depression_deg),
                  measure::DegToRad(key.pointing.roll_deg)};
  measure::CameraView before = after;
  if (fit.accepted) {
    before.angles.azimuth_rad -= measure::DegToRad(fit.correction_deg[0]);
    before.angles.depression_rad -= measure::DegToRad(fit.correction_deg[1]);
    before.angles.roll_rad -= measure::DegToRad(fit.correction_deg[2]);
  }
  if (anchor.accepted) {
    before.angles.azimuth_rad -= measure::DegToRad(anchor.correction_deg[0]);
    before.angles.depression_rad -= measure::DegToRad(anchor.correction_deg[1]);
  }
  const measure::CameraView tv = TrueViewLike(after, truth_cam, truth);
  const Eigen::Vector2d e0 = MeanGroundAngleError(before, tv, surface_up_m);
  const Eigen::Vector2d e1 = MeanGroundAngleError(after, tv, surface_up_m);
  std::fprintf(stderr,
               "[bench]  %s keyframe shoreline fit: %s, %d samples, rms %.2f px, correction "
               "az %+.4f dep %+.4f roll %+.4f deg (sigma dep %.4f); mean dep error %+.4f -> "
               "%+.4f deg, bearing %+.4f -> %+.4f deg; marker anchor %s%s\n",
               name.c_str(), fit.accepted ? "accepted" : fit.reason.c_str(), fit.samples,
               fit.rms_px, fit.correction_deg[0], fit.correction_deg[1], fit.correction_deg[2],
               fit.sigma_deg[1], e0.x(), e1.x(), e0.y(), e1.y(),
               anchor.reason.empty() ? "-" : anchor.reason.c_str(), AnchorDetail(anchor).c_str());
}

// " (ecc-normalized, correlation 0.83, correction az/dep/roll ...)" for an accepted registration.
std::string RegistrationDetail(const measure::StationCameraResult& c) {
  if (!c.refinement || !c.refinement->accepted) return "";
  const measure::PoseCorrection& r = *c.refinement;
  char buf[160];
  std::snprintf(buf, sizeof buf,
                " (%s, correlation %.3f, correction %+.4f/%+.4f/%+.4f deg, image rotation %+.4f "
                "deg)",
                r.motion.method.c_str(), r.motion.correlation, r.dpan_deg, r.dtilt_deg, r.droll_deg,
                r.motion.rotation_deg);
  return buf;
}

// Scorer diagnostics: the view's ground error at its own edge pixels against the true camera
// (truth pointing and intrinsics). The radial error is read as a depression error and fitted as
// a + b x + c y over normalised image coordinates (b: roll-like, c: focal-like); the bearing
// error as a mean. Convention-free, unlike comparing axis angles.
void PrintViewGroundError(const std::string& name, const measure::StationCameraResult& c,
                          const sim::ScenarioCamera& truth_cam, const sim::TruePointing& truth,
                          double surface_up_m) {
  const measure::CameraView tv = TrueViewLike(c.view, truth_cam, truth);
  const double h = c.view.center_in_enu.z() - surface_up_m;
  const Eigen::Vector2d foot = c.view.center_in_enu.head<2>();
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  double bearing_sum = 0.0, radial_abs = 0.0, dep_sum = 0.0;
  int n = 0;
  for (const auto& line : c.edges) {
    for (const auto& q : line.points) {
      const Eigen::Vector2d px(q.x, q.y);
      const auto hp = measure::IntersectSurface(c.view.center_in_enu,
                                                measure::EnuRayFromPixel(c.view, px), surface_up_m);
      const auto ht = measure::IntersectSurface(tv.center_in_enu, measure::EnuRayFromPixel(tv, px),
                                                surface_up_m);
      if (!hp.ok() || !ht.ok()) continue;
      const Eigen::Vector2d gp = hp.point_in_enu.head<2>() - foot;
      const Eigen::Vector2d gt = ht.point_in_enu.head<2>() - foot;
      const double dep = std::atan2(h, gp.norm()) - std::atan2(h, gt.norm());
      const double x = (px.x() - c.view.intrinsics.cx) / c.view.intrinsics.fx;
      const double y = (px.y() - c.view.intrinsics.cy) / c.view.intrinsics.fy;
      const Eigen::Vector3d a(1.0, x, y);
      ata += a * a.transpose();
      atb += a * dep;
      bearing_sum += std::remainder(std::atan2(gp.x(), gp.y()) - std::atan2(gt.x(), gt.y()),
                                    2 * M_PI);
      radial_abs += std::abs(gp.norm() - gt.norm());
      dep_sum += dep;
      ++n;
    }
  }
  if (n < 10) return;
  ata += 1e-9 * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d fit = ata.ldlt().solve(atb);
  std::fprintf(stderr,
               "[bench]  %s: view ground error at %d edge px: dep %+.4f deg + %+.4f x + %+.4f y, "
               "bearing %+.4f deg, mean |radial| %.2f m; mean dep %+.4f deg, dep corr %+.4f (%d)\n",
               name.c_str(), n, measure::RadToDeg(fit(0)), measure::RadToDeg(fit(1)),
               measure::RadToDeg(fit(2)), measure::RadToDeg(bearing_sum / n), radial_abs / n,
               measure::RadToDeg(dep_sum / n), c.depression_correction_deg, c.correction_samples);
}

// Scorer diagnostics: every view's edge points against the true ice edge, signed along the
// edge's normal (+ = the point lies inside the true ice: the view's ice comes out short), binned
// by how the view sees the edge (|n.u|: 0 side-on, 1 radial) and its range; once through the
// true camera (the segmentation's own error) and once through the measured pose (total).
void PrintEdgeNormalErrors(const std::vector<measure::StationResult>& results,
                           const std::vector<std::vector<sim::TruePointing>>& truths,
                           const sim::Scenario& scenario, const std::vector<sim::Polygon>& polygons,
                           double surface_up_m) {
  constexpr int kBins = 3, kRanges = 3;
  double sum[2][kBins][kRanges] = {}, sum2[2][kBins][kRanges] = {};
  int n[kBins][kRanges] = {};
  for (std::size_t s = 0; s < results.size(); ++s) {
    for (std::size_t k = 0; k < results[s].cameras.size(); ++k) {
      const auto& c = results[s].cameras[k];
      const measure::CameraView tv = TrueViewLike(c.view, scenario.cameras[c.camera], truths[s][k]);
      for (const auto& line : c.edges) {
        for (const auto& q : line.points) {
          const Eigen::Vector2d px(q.x, q.y);
          const auto ht = measure::IntersectSurface(tv.center_in_enu,
                                                    measure::EnuRayFromPixel(tv, px), surface_up_m);
          const auto hm = measure::IntersectSurface(
              c.view.center_in_enu, measure::EnuRayFromPixel(c.view, px), surface_up_m);
          if (!ht.ok() || !hm.ok()) continue;
          const Eigen::Vector2d pt = ht.point_in_enu.head<2>();
          const Eigen::Vector2d pm = hm.point_in_enu.head<2>();
          // Nearest truth segment to the true-camera point; its left is the ice.
          const NearestSegment seg = NearestTruthSegment(pt, polygons);
          if (seg.distance > 5.0) continue;
          const Eigen::Vector2d t = (seg.b - seg.a).normalized();
          const Eigen::Vector2d inward(-t.y(), t.x());
          const Eigen::Vector2d to_point = pt - c.view.center_in_enu.head<2>();
          const Eigen::Vector2d u = to_point.normalized();
          const double range = to_point.norm();
          const int bin = std::min(kBins - 1, static_cast<int>(std::abs(inward.dot(u)) * kBins));
          const int rb = range < 100 ? 0 : range < 200 ? 1 : 2;
          const double et = (pt - seg.a).dot(inward), em = (pm - seg.a).dot(inward);
          sum[0][bin][rb] += et;
          sum2[0][bin][rb] += et * et;
          sum[1][bin][rb] += em;
          sum2[1][bin][rb] += em * em;
          ++n[bin][rb];
        }
      }
    }
  }
  for (int b = 0; b < kBins; ++b) {
    for (int r = 0; r < kRanges; ++r) {
      if (n[b][r] == 0) continue;
      auto rms = [&](int i) { return std::sqrt(sum2[i][b][r] / n[b][r]); };
      std::fprintf(stderr,
                   "[bench]  edge points |n.u| %.2f-%.2f range %s: %6d, true camera mean %+.3f "
                   "rms %.3f m; measured pose mean %+.3f rms %.3f m\n",
                   static_cast<double>(b) / kBins, static_cast<double>(b + 1) / kBins,
                   r == 0   ? "<100"
                   : r == 1 ? "100-200"
                            : ">200",
                   n[b][r], sum[0][b][r] / n[b][r], rms(0), sum[1][b][r] / n[b][r], rms(1));
    }
  }
}

}  // namespace

void AccuracyOptions::Check() const {
  if (!(gsd_m > 0.0)) throw std::invalid_argument("AccuracyOptions.gsd_m: must be > 0");
  if (keyframe_captures < 1 || keyframe_captures > 16) {
    throw std::invalid_argument("AccuracyOptions.keyframe_captures: must be in 1..16, got " +
                                std::to_string(keyframe_captures));
  }
  if (!(bev_cell_m > 0.0)) throw std::invalid_argument("AccuracyOptions.bev_cell_m: must be > 0");
  if (!(edge_sample_m > 0.0)) {
    throw std::invalid_argument("AccuracyOptions.edge_sample_m: must be > 0");
  }
  calibration.Check();
  pipeline.Check();
}

EdgeScore ScoreEdge(const measure::IceMap& map, const std::vector<sim::Polygon>& truth,
                    const Ring2& shoreline, double step_m, double shore_exclusion_m,
                    std::vector<Eigen::Vector3d>* samples_out) {
  EdgeScore score;
  const std::vector<TruthSample> samples =
      SampleTruthEdge(truth, shoreline, step_m, shore_exclusion_m);
  score.samples = static_cast<int>(samples.size());
  if (samples.empty()) return score;
  // Marching squares on the fused probability over observed cells: segments of the 0.5 level.
  const cv::Mat1b& raster = map.raster;
  const cv::Mat1f& prob = map.ice_probability;
  auto observed = [&](int r, int c) {
    return raster(r, c) == measure::kCellWater || raster(r, c) == measure::kCellIce;
  };
  auto value = [&](int r, int c) {
    return raster(r, c) == measure::kCellIce ? std::max(prob(r, c), 0.5f + 1e-4f)
                                             : std::min(prob(r, c), 0.5f - 1e-4f);
  };
  const double bucket = 2.0;
  std::map<std::pair<int, int>, std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>> grid;
  for (int r = 0; r + 1 < raster.rows; ++r) {
    for (int c = 0; c + 1 < raster.cols; ++c) {
      if (!observed(r, c) || !observed(r + 1, c) || !observed(r, c + 1) || !observed(r + 1, c + 1))
        continue;
      const int rr[4] = {r, r, r + 1, r + 1};
      const int cc[4] = {c, c + 1, c + 1, c};  // around the square
      double v[4];
      Eigen::Vector2d p[4];
      for (int k = 0; k < 4; ++k) {
        v[k] = value(rr[k], cc[k]) - 0.5;
        p[k] = map.CellCentre(rr[k], cc[k]);
      }
      std::vector<Eigen::Vector2d> cross;
      for (int k = 0; k < 4; ++k) {
        const int k2 = (k + 1) % 4;
        if ((v[k] > 0) != (v[k2] > 0)) {
          const double t = v[k] / (v[k] - v[k2]);
          cross.push_back(p[k] + t * (p[k2] - p[k]));
        }
      }
      for (std::size_t k = 0; k + 1 < cross.size(); k += 2) {
        const Eigen::Vector2d mid = 0.5 * (cross[k] + cross[k + 1]);
        grid[{static_cast<int>(std::floor(mid.x() / bucket)),
              static_cast<int>(std::floor(mid.y() / bucket))}]
            .emplace_back(cross[k], cross[k + 1]);
      }
    }
  }
  const double cap_m = 50.0;
  std::vector<double> d;
  d.reserve(samples.size());
  for (const auto& s : samples) {
    const int bx = static_cast<int>(std::floor(s.p.x() / bucket));
    const int by = static_cast<int>(std::floor(s.p.y() / bucket));
    double best = cap_m;
    for (int ring = 0; ring * bucket - bucket < best && ring * bucket < cap_m; ++ring) {
      for (int dy = -ring; dy <= ring; ++dy) {
        for (int dx = -ring; dx <= ring; ++dx) {
          if (std::max(std::abs(dx), std::abs(dy)) != ring) continue;
          auto it = grid.find({bx + dx, by + dy});
          if (it == grid.end()) continue;
          for (const auto& seg : it->second) {
            best = std::min(best, SegmentDistance(s.p, seg.first, seg.second));
          }
        }
      }
    }
    d.push_back(best);
    if (samples_out != nullptr) samples_out->emplace_back(s.p.x(), s.p.y(), best);
  }
  double sum2 = 0.0;
  for (double x : d) sum2 += x * x;
  score.rmse_m = std::sqrt(sum2 / d.size());
  score.p95_m = Percentile(d, 0.95);
  return score;
}

AccuracyReport RunAccuracy(const sim::Scenario& scenario, const AccuracyOptions& options) {
  options.Check();
  const SiteKnowledge site = SiteKnowledgeFromScenario(scenario);
  AccuracyReport report;
  report.scenario = scenario.name;
  report.method = measure::PipelineMethodName(options.method);
  report.reservoir_area_m2 = site.reservoir_area_m2;
  if (scenario.ice.empty()) throw std::invalid_argument("scenario " + scenario.name + ": no ice[]");
  if (scenario.cameras.size() < 2 && options.method != measure::PipelineMethod::kMono) {
    throw std::invalid_argument("scenario " + scenario.name + ": method " + report.method +
                                " needs two cameras");
  }

  sim::RenderOptions render;
  render.truth_mask = false;
  render.noise_seed = options.seed;
  sim::RenderOptions render_truth = render;
  render_truth.truth_mask = true;
  const sim::Renderer renderer(scenario, render);
  std::vector<SimCamera> cams;
  const sim::Clock::time_point t_cal = scenario.ice.front().from;
  for (std::size_t i = 0; i < scenario.cameras.size(); ++i) {
    cams.emplace_back(scenario.cameras[i], renderer,
                      options.seed * 7919u + static_cast<unsigned>(i) * 104729u + 1u,
                      sim::PtzMechanics::Options{}, t_cal);
  }
  auto log = [&](const std::string& msg) {
    if (options.verbose) std::fprintf(stderr, "[bench] %s\n", msg.c_str());
  };

  // 1. Calibration from the GCP targets.
  report.calibrations = CalibrateSimCameras(site, cams, options.calibration);
  log("calibrated " + std::to_string(report.calibrations.size()) + " cameras");
  if (options.oracle_calibration) {
    for (std::size_t i = 0; i < report.calibrations.size(); ++i) {
      auto& cal = report.calibrations[i].calibration;
      const auto& t = scenario.cameras[i].truth;
      cal.mount.pan_zero_azimuth_deg = t.pan_zero_azimuth_deg;
      cal.mount.tilt_offset_deg = t.tilt_offset_deg;
      cal.mount.roll_deg = t.roll_deg;
      cal.principal_offset_px = t.principal_offset_px;
      cal.focal_scale_by_zoom = {{0.0, t.focal_scale}};
      cal.k1_offset = t.k1_offset;
    }
  }
  if (options.verbose) {
    // Scorer diagnostics: the solved offsets against the scenario's truth.
    for (std::size_t i = 0; i < report.calibrations.size(); ++i) {
      const auto& cal = report.calibrations[i].calibration;
      const auto& t = scenario.cameras[i].truth;
      std::string fs;
      for (const auto& z : cal.focal_scale_by_zoom) {
        fs += " " + std::to_string(z.first) + ":" + std::to_string(z.second);
      }
      const SimCameraCalibration& sc = report.calibrations[i];
      std::fprintf(stderr,
                   "[bench] %s calibration: %zu marker sightings in %d frames shot, %d with two or "
                   "more (pair pass: %d of %d frames)\n",
                   scenario.cameras[i].id.c_str(), sc.observations.size(), sc.frames,
                   FramesWithSeveralMarkers(sc.observations), sc.pair_frames_used, sc.pair_frames);
      std::fprintf(stderr,
                   "[bench] %s calibration (truth): pan0 %.4f (%.4f) tilt %.4f (%.4f) roll %.4f "
                   "(%.4f) principal %.2f,%.2f (%.2f,%.2f) focal scale%s (%.4f), rms %.2f px\n",
                   scenario.cameras[i].id.c_str(), cal.mount.pan_zero_azimuth_deg,
                   t.pan_zero_azimuth_deg, cal.mount.tilt_offset_deg, t.tilt_offset_deg,
                   cal.mount.roll_deg, t.roll_deg, cal.principal_offset_px.x(),
                   cal.principal_offset_px.y(), t.principal_offset_px.x(),
                   t.principal_offset_px.y(), fs.c_str(), t.focal_scale, cal.rms_px);
    }
  }

  // 2. The patrol from the shoreline.
  std::vector<measure::PatrolCamera> pcams;
  std::vector<measure::PipelineCamera> pipe_cams;
  for (std::size_t i = 0; i < site.cameras.size(); ++i) {
    const SiteCamera& sc = site.cameras[i];
    measure::PatrolCamera pc;
    pc.id = sc.id;
    pc.center_in_enu = sc.center_in_enu;
    pc.lens = sc.lens;
    pc.calibration = report.calibrations[i].calibration;
    pc.tilt_min_deg = sc.tilt_min_deg;
    pc.tilt_max_deg = sc.tilt_max_deg;
    pcams.push_back(pc);
    measure::PipelineCamera pl;
    pl.id = sc.id;
    pl.center_in_enu = sc.center_in_enu;
    pl.lens = sc.lens;
    pl.calibration = pc.calibration;
    for (const SiteGcp& g : site.gcps) pl.markers.push_back({g.id, g.marker_id, g.enu});
    // Residual error model: the calibrated pointing noise of one frame (from the residuals).
    double s2 = 0.0;
    for (const auto& r : pc.calibration.residuals) s2 += std::pow(r.residual_m / r.range_m, 2);
    const double sigma_deg =
        std::sqrt(s2 / std::max<std::size_t>(1, 2 * pc.calibration.residuals.size())) * 180 / M_PI;
    const bool refined = options.method == measure::PipelineMethod::kStereoRefined;
    pl.error.bearing_deg = refined ? std::max(0.3 * sigma_deg, 0.005) : sigma_deg;
    pl.error.depression_deg = sigma_deg;
    pipe_cams.push_back(pl);
  }
  measure::PatrolPlanOptions plan_opts;
  plan_opts.gsd_m = options.gsd_m;
  plan_opts.max_stations = options.max_stations;
  plan_opts.shore_radial_gsd_m = options.shore_radial_gsd_m;
  report.plan = measure::PlanPatrol(site.shoreline, site.surface_up_m, pcams, plan_opts);
  log("planned " + std::to_string(report.plan.stations.size()) + " stations, stereo coverage " +
      std::to_string(report.plan.stereo_coverage) + ", " +
      std::to_string(report.plan.shore_stations) + " shore stations, shore coverage " +
      std::to_string(report.plan.shore_coverage));
  for (const auto& st : report.plan.stations) {
    std::string line = st.name + (st.shore ? " shore" : "") + " aim (" +
                       std::to_string(st.target_en.x()) + ", " + std::to_string(st.target_en.y()) +
                       ")";
    for (const auto& p : st.poses) {
      line += " " + site.cameras[p.camera].id + " pan " + std::to_string(p.pan_deg) + " tilt " +
              std::to_string(p.tilt_deg) + " zoom " + std::to_string(p.zoom);
    }
    log(line);
  }

  // 3. Reference keyframes: several captures per station on alternating approaches.
  measure::KeyframeStore keyframes;
  if (options.method == measure::PipelineMethod::kStereoRefined) {
    for (const auto& st : report.plan.stations) {
      for (const auto& pose : st.poses) {
        SimCamera& cam = cams[pose.camera];
        std::vector<measure::StationFrame> frames;
        sim::TruePointing first_truth;  // scorer diagnostics
        for (int k = 0; k < options.keyframe_captures; ++k) {
          const double side = (k % 2 == 0) ? -1.0 : 1.0;
          cam.MoveTo({pose.pan_deg + side * 0.5, pose.tilt_deg + side * 0.5, pose.zoom});
          const Capture cap = cam.MoveAndCapture({pose.pan_deg, pose.tilt_deg, pose.zoom}, render);
          if (k == 0) first_truth = cap.frame.pointing;
          frames.push_back({pose.camera, cap.frame.image, cap.reported.pan_deg,
                            cap.reported.tilt_deg, cap.reported.zoom});
        }
        measure::ShorelineFitResult fit;
        measure::MarkerAnchorResult anchor;
        auto key = measure::BuildKeyframe(frames, pipe_cams[pose.camera], site.shoreline,
                                          site.gauge_up_m.front(), options.pipeline, &fit, &anchor);
        if (options.verbose && key && options.pipeline.keyframe_shoreline_fit) {
          PrintKeyframeFit(st.name + " " + pipe_cams[pose.camera].id, fit, anchor, *key,
                           pipe_cams[pose.camera], frames.front(), scenario.cameras[pose.camera],
                           first_truth, site.gauge_up_m.front());
        }
        if (key) keyframes.Set(st.name, pipe_cams[pose.camera].id, std::move(*key));
      }
    }
    log("reference keyframes taken");
  }

  // 4. Every ice epoch: one patrol.
  measure::StationPipelineOptions pipeline = options.pipeline;
  pipeline.method = options.method;
  measure::IceMapOptions map_opts;
  map_opts.cell_m = options.bev_cell_m;
  const int n_epochs = options.max_epochs < 0
                           ? static_cast<int>(scenario.ice.size())
                           : std::min<int>(options.max_epochs, scenario.ice.size());
  std::vector<double> rmses;
  // Scorer: the ice edge is scored inside the true waterline (the survey's may be decimetres off).
  const measure::Ring2 true_shore(scenario.TrueWaterline().begin(), scenario.TrueWaterline().end());
  // The roll learnt from the stereo anchors, carried from patrol to patrol as the daemon would.
  measure::RollSelfCalState roll_state;
  measure::AppearanceStore appearance;
  for (int e = 0; e < n_epochs; ++e) {
    const sim::IceEpoch& epoch = scenario.ice[e];
    // The level gauge's reading for this patrol, as the daemon's site.surface.file gives it.
    const double surface_up = site.gauge_up_m[e];
    // Shortly after the epoch starts (and before the next one).
    sim::Clock::time_point t = epoch.from + std::chrono::minutes(30);
    if (e + 1 < static_cast<int>(scenario.ice.size())) {
      t = std::min(t, epoch.from + (scenario.ice[e + 1].from - epoch.from) / 4);
    }
    for (auto& c : cams) c.SetTime(std::max(t, c.now()));
    FrameScore fs;
    fs.from = epoch.from_iso;
    fs.truth_area_m2 = epoch.truth_area_m2;
    std::vector<measure::StationResult> results;
    std::vector<std::vector<sim::TruePointing>> epoch_truths;  // scorer diagnostics
    for (const auto& st : report.plan.stations) {
      std::vector<measure::StationFrame> frames;
      std::vector<sim::TruePointing> truths;
      const auto t_render = std::chrono::steady_clock::now();
      std::vector<cv::Mat> truth_masks;  // scorer diagnostics only (verbose, dump_frames)
      for (const auto& pose : st.poses) {
        const Capture cap = cams[pose.camera].MoveAndCapture(
            {pose.pan_deg, pose.tilt_deg, pose.zoom},
            options.verbose || options.dump_frames ? render_truth : render);
        frames.push_back({pose.camera, cap.frame.image, cap.reported.pan_deg,
                          cap.reported.tilt_deg, cap.reported.zoom});
        truths.push_back(cap.frame.pointing);
        truth_masks.push_back(cap.frame.truth_mask);
      }
      fs.render_seconds += WallSince(t_render);
      epoch_truths.push_back(truths);
      const auto t0 = std::chrono::steady_clock::now();
      results.push_back(measure::ProcessStation(st.name, frames, pipe_cams, site.shoreline,
                                                surface_up, &keyframes, pipeline, &appearance));
      if (e == 0 && options.open_water_references && epoch.polygons.empty()) {
        measure::RecordOpenWater(results.back(), pipe_cams, &appearance);
      }
      fs.seconds += WallSince(t0);
      if (options.dump_frames && !options.diagnostics_prefix.empty()) {
        const auto& res = results.back();
        for (std::size_t k = 0; k < res.cameras.size(); ++k) {
          const std::string base = options.diagnostics_prefix + std::to_string(e) + "_" + st.name +
                                   "_" + pipe_cams[res.cameras[k].camera].id + "_";
          cv::imwrite(base + "frame.png", frames[k].image);
          cv::imwrite(base + "roi.png", res.cameras[k].roi);
          cv::imwrite(base + "mask.png", res.cameras[k].mask * 100);
          if (!truth_masks[k].empty()) cv::imwrite(base + "truth.png", truth_masks[k] * 60);
        }
      }
      if (options.verbose) {
        // Scorer diagnostics: pose errors before/after the pipeline, stage times.
        const auto& res = results.back();
        for (std::size_t k = 0; k < res.cameras.size(); ++k) {
          const auto& c = res.cameras[k];
          auto err = [&](const measure::ViewAngles& a) {
            return Eigen::Vector2d(
                std::remainder(measure::RadToDeg(a.azimuth_rad) - truths[k].azimuth_deg, 360.0),
                measure::RadToDeg(a.depression_rad) - truths[k].depression_deg);
          };
          const Eigen::Vector2d e0 = err(c.reported_view.angles), e1 = err(c.view.angles);
          const SegVsTruth sv = CompareSegmentation(c.mask, c.roi, truth_masks[k]);
          std::vector<double> d_st, d_mo;
          for (const auto& line : c.triangulated.polylines) {
            for (const auto& p : line) {
              (p.source == measure::EdgePointSource::kStereo ? d_st : d_mo)
                  .push_back(NearestTruthSegment(p.point_en, epoch.polygons).distance);
            }
          }
          std::fprintf(stderr,
                       "[bench]  %s %s: triangulated to truth edge: stereo %zu median %.2f p90 "
                       "%.2f m; mono %zu median %.2f p90 %.2f m\n",
                       st.name.c_str(), pipe_cams[c.camera].id.c_str(), d_st.size(),
                       Percentile(d_st, 0.5), Percentile(d_st, 0.9), d_mo.size(),
                       Percentile(d_mo, 0.5), Percentile(d_mo, 0.9));
          PrintViewGroundError(st.name + " " + pipe_cams[c.camera].id, c,
                               scenario.cameras[c.camera], truths[k], surface_up);
          std::fprintf(stderr,
                       "[bench]  %s %s: seg vs truth in ROI: ice IoU %.3f, truth ice %.3f, "
                       "missed ice %.4f, false ice %.4f, undecided %.4f, ROI on land %.4f\n",
                       st.name.c_str(), pipe_cams[c.camera].id.c_str(), sv.ice_iou,
                       sv.truth_ice_share, sv.missed_ice, sv.false_ice, sv.undecided,
                       sv.roi_on_land);
          std::fprintf(stderr,
                       "[bench]  %s %s: az/dep error %.4f/%.4f -> %.4f/%.4f deg, refine %s%s, "
                       "shoreline fit %s, marker anchor %s%s, dep corr %.4f (%d), stereo %d mono "
                       "%d, ice %.2f (%s)\n",
                       st.name.c_str(), pipe_cams[c.camera].id.c_str(), e0.x(), e0.y(), e1.x(),
                       e1.y(), c.refinement ? c.refinement->reason.c_str() : "-",
                       RegistrationDetail(c).c_str(),
                       !c.shoreline_fit            ? "-"
                       : c.shoreline_fit->accepted ? "accepted"
                                                   : c.shoreline_fit->reason.c_str(),
                       c.marker_anchor ? c.marker_anchor->reason.c_str() : "-",
                       c.marker_anchor ? AnchorDetail(*c.marker_anchor).c_str() : "",
                       c.depression_correction_deg, c.correction_samples,
                       c.triangulated.stereo_points, c.triangulated.mono_points,
                       c.segmentation.ice_fraction, c.segmentation.decision.c_str());
        }
        std::fprintf(stderr,
                     "[bench]  %s times: roi %.2f refine %.2f seg %.2f edge %.2f stereo %.2f s\n",
                     st.name.c_str(), res.timings.roi_s, res.timings.refinement_s,
                     res.timings.segmentation_s, res.timings.edge_s, res.timings.correspondence_s);
      }
    }
    if (options.oracle_poses) {
      for (std::size_t s = 0; s < results.size(); ++s) {
        for (std::size_t k = 0; k < results[s].cameras.size(); ++k) {
          auto& c = results[s].cameras[k];
          c.view = TrueViewLike(c.view, scenario.cameras[c.camera], epoch_truths[s][k]);
        }
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (options.method != measure::PipelineMethod::kMono && options.roll_selfcal &&
        !options.oracle_poses) {
      const auto fits = measure::SelfCalibrateRoll(pipe_cams, surface_up, pipeline, options.roll,
                                                   &results, &roll_state);
      for (const auto& f : fits) {
        log(pipe_cams[f.camera].id + " roll self-calibration: prior " +
            std::to_string(f.prior_deg) + " deg, this patrol " +
            (f.measured ? "measured" : "not measured") + ", applied " +
            std::to_string(f.roll_correction_deg) + " deg (std error " +
            std::to_string(f.std_error_deg) + " deg, " + std::to_string(f.anchors) +
            " anchors in " + std::to_string(f.views) + " views); focal " +
            (f.focal_applied ? "x " + std::to_string(f.focal_factor) : std::string("unchanged")) +
            " (std error " + std::to_string(f.focal_std_error) + ")");
      }
      if (options.verbose) {
        for (std::size_t s = 0; s < results.size(); ++s) {
          for (std::size_t k = 0; k < results[s].cameras.size(); ++k) {
            const auto& c = results[s].cameras[k];
            PrintViewGroundError(results[s].station + " " + pipe_cams[c.camera].id + " (roll)", c,
                                 scenario.cameras[c.camera], epoch_truths[s][k], surface_up);
          }
        }
      }
    }
    if (options.verbose) {
      PrintEdgeNormalErrors(results, epoch_truths, scenario, epoch.polygons, surface_up);
    }
    const measure::IceMap map =
        measure::MergePatrol(results, pipe_cams, site.shoreline, surface_up, map_opts);
    fs.seconds += WallSince(t0);
    fs.stations = static_cast<int>(results.size());
    // The unobserved share of the reservoir (coverage < 1) is assumed to hold ice at the
    // observed ice fraction: observed ice / coverage.
    fs.area_m2 = map.coverage > 0.0 ? map.ice_area_m2 / map.coverage : 0.0;
    fs.area_abs_error_m2 = std::abs(fs.area_m2 - fs.truth_area_m2);
    fs.coverage = map.coverage;

    // Scorer: edges against the truth polygons, and the PTZ-only precision on them.
    std::vector<Eigen::Vector3d> edge_samples;
    const EdgeScore es = ScoreEdge(map, epoch.polygons, true_shore, options.edge_sample_m,
                                   options.shore_exclusion_m, &edge_samples);
    if (!options.diagnostics_prefix.empty()) {
      // Scorer diagnostics: every truth-edge sample with its distance, and the map's raster.
      const std::string base = options.diagnostics_prefix + std::to_string(e);
      if (FILE* f = std::fopen((base + "_edge.csv").c_str(), "w")) {
        std::fprintf(f, "e,n,d\n");
        for (const auto& q : edge_samples) std::fprintf(f, "%.2f,%.2f,%.3f\n", q.x(), q.y(), q.z());
        std::fclose(f);
      }
      if (FILE* f = std::fopen((base + "_map.txt").c_str(), "w")) {
        std::fprintf(f, "%d %d %.4f %.3f %.3f\n", map.raster.rows, map.raster.cols, map.cell_m,
                     map.raster_origin_en.x(), map.raster_origin_en.y());
        std::fwrite(map.raster.data, 1, map.raster.total(), f);
        std::fclose(f);
      }
    }
    fs.edge_rmse_m = es.rmse_m;
    fs.edge_p95_m = es.p95_m;
    fs.edge_samples = es.samples;
    std::vector<double> sn;
    for (const auto& s : SampleTruthEdge(epoch.polygons, true_shore, options.edge_sample_m,
                                         options.shore_exclusion_m)) {
      std::vector<measure::EdgeView> views;
      for (std::size_t c = 0; c < site.cameras.size(); ++c) {
        // The station that frames this point for camera c: the nearest aim point.
        const measure::StationPose* best = nullptr;
        double best_d = 1e300;
        for (const auto& st : report.plan.stations) {
          for (const auto& p : st.poses) {
            const double d = (st.target_en - s.p).norm();
            if (p.camera == static_cast<int>(c) && d < best_d) {
              best_d = d;
              best = &p;
            }
          }
        }
        if (best == nullptr) continue;
        const auto& sc = site.cameras[c];
        const measure::Intrinsics k = measure::IntrinsicsAtZoom(
            sc.lens, pcams[c].calibration.LensAt(best->zoom), best->zoom);
        const Eigen::Vector2d los = s.p - sc.center_in_enu.head<2>();
        const double r = los.norm();
        const double h = sc.center_in_enu.z() - scenario.TrueSurfaceUp(&epoch);
        const double sigma = PointingSigmaRad(scenario.cameras[c]);
        measure::EdgeView v;
        v.line_of_sight = los;
        v.sigma_lateral_m = measure::LateralPrecision(r, sigma, 0.3, k.fx);
        v.sigma_radial_m = measure::RadialPrecision(r, h, sigma, k.fy, 0.3, 0.02);
        views.push_back(v);
      }
      const double v = measure::EdgeNormalPrecision(s.normal, views);
      if (std::isfinite(v)) sn.push_back(v);
    }
    fs.edge_ptz_limit_m = Percentile(sn, 0.5);
    if (es.samples > 0) rmses.push_back(fs.edge_rmse_m);
    report.max_area_abs_error_m2 = std::max(report.max_area_abs_error_m2, fs.area_abs_error_m2);
    log(fs.from + ": area " + std::to_string(fs.area_m2) + " truth " +
        std::to_string(fs.truth_area_m2) + " rmse " + std::to_string(fs.edge_rmse_m));
    report.frames.push_back(fs);
  }
  report.max_area_error_pct_of_reservoir =
      100.0 * report.max_area_abs_error_m2 / std::max(report.reservoir_area_m2, 1e-9);
  report.median_edge_rmse_m = Percentile(rmses, 0.5);
  return report;
}

nlohmann::json AccuracyJson(const AccuracyReport& report) {
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : report.frames) {
    frames.push_back({{"from", f.from},
                      {"truth_area_m2", f.truth_area_m2},
                      {"area_m2", f.area_m2},
                      {"area_abs_error_m2", f.area_abs_error_m2},
                      {"edge_rmse_m", f.edge_rmse_m},
                      {"edge_p95_m", f.edge_p95_m},
                      {"edge_ptz_limit_m", f.edge_ptz_limit_m},
                      {"coverage", f.coverage},
                      {"seconds", f.seconds}});
  }
  return {{"scenario", report.scenario},
          {"method", report.method},
          {"frames", frames},
          {"summary",
           {{"max_area_abs_error_m2", report.max_area_abs_error_m2},
            {"max_area_error_pct_of_reservoir", report.max_area_error_pct_of_reservoir},
            {"median_edge_rmse_m", report.median_edge_rmse_m}}}};
}

std::string AccuracyTable(const AccuracyReport& r) {
  std::string out;
  char line[320];
  std::snprintf(line, sizeof(line), "scenario %s, method %s, %zu stations, reservoir %.0f m2\n",
                r.scenario.c_str(), r.method.c_str(), r.plan.stations.size(), r.reservoir_area_m2);
  out += line;
  std::snprintf(line, sizeof(line), "%-22s %10s %10s %9s %6s %8s %8s %8s %6s %7s\n", "from",
                "truth_m2", "area_m2", "err_m2", "err%", "rmse_m", "p95_m", "ptzlim_m", "cover",
                "sec");
  out += line;
  for (const auto& f : r.frames) {
    std::snprintf(line, sizeof(line), "%-22s %10.1f %10.1f %9.1f %6.3f %8.3f %8.3f %8.3f %6.3f %7.2f\n",
                  f.from.c_str(), f.truth_area_m2, f.area_m2, f.area_abs_error_m2,
                  100.0 * f.area_abs_error_m2 / std::max(r.reservoir_area_m2, 1e-9),
                  f.edge_rmse_m, f.edge_p95_m, f.edge_ptz_limit_m, f.coverage, f.seconds);
    out += line;
  }
  std::snprintf(line, sizeof(line),
                "summary: max area error %.1f m2 (%.3f %% of the reservoir), median edge RMSE "
                "%.3f m\n",
                r.max_area_abs_error_m2, r.max_area_error_pct_of_reservoir, r.median_edge_rmse_m);
  out += line;
  return out;
}

}  // namespace icewatch::bench
