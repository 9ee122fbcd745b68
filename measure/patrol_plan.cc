#include "measure/patrol_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace icewatch::measure {

void PatrolPlanOptions::Check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("PatrolPlanOptions.") + name + ": must be > 0, got " +
                                  std::to_string(v));
    }
  };
  positive(gsd_m, "gsd_m");
  positive(sample_spacing_m, "sample_spacing_m");
  positive(max_gsd_factor, "max_gsd_factor");
  if (max_radial_gsd_m < 0.0) {
    throw std::invalid_argument("PatrolPlanOptions.max_radial_gsd_m: must be >= 0, got " +
                                std::to_string(max_radial_gsd_m));
  }
  if (candidate_spacing_m < 0.0) {
    throw std::invalid_argument("PatrolPlanOptions.candidate_spacing_m: must be >= 0");
  }
  if (image_margin < 0.0 || image_margin >= 0.5) {
    throw std::invalid_argument("PatrolPlanOptions.image_margin: must be in [0, 0.5), got " +
                                std::to_string(image_margin));
  }
  if (shore_radial_gsd_m < 0.0 || !std::isfinite(shore_radial_gsd_m)) {
    throw std::invalid_argument("PatrolPlanOptions.shore_radial_gsd_m: must be >= 0, got " +
                                std::to_string(shore_radial_gsd_m));
  }
  if (shore_radial_gsd_m > 0.0) {
    positive(shore_offset_m, "shore_offset_m");
    positive(shore_spacing_m, "shore_spacing_m");
    if (max_shore_stations < 0) {
      throw std::invalid_argument("PatrolPlanOptions.max_shore_stations: must be >= 0, got " +
                                  std::to_string(max_shore_stations));
    }
  }
  if (max_stations < 1) {
    throw std::invalid_argument("PatrolPlanOptions.max_stations: must be >= 1, got " +
                                std::to_string(max_stations));
  }
}

bool PointInRing(const Ring2& ring, const Eigen::Vector2d& p) {
  bool inside = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const auto& a = ring[i];
    const auto& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

namespace {

std::vector<Eigen::Vector2d> GridInside(const Ring2& ring, double spacing) {
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& p : ring) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  std::vector<Eigen::Vector2d> pts;
  for (double n = lo.y() + 0.5 * spacing; n < hi.y(); n += spacing) {
    for (double e = lo.x() + 0.5 * spacing; e < hi.x(); e += spacing) {
      if (PointInRing(ring, {e, n})) pts.emplace_back(e, n);
    }
  }
  return pts;
}

// Whether p projects into the view with `margin` (a share of each side) kept free at the borders.
bool InsideMargins(const CameraView& view, const Eigen::Vector3d& p, double margin) {
  const Projection pr = PixelFromEnuPoint(view, p);
  if (!pr.ok()) return false;
  const double mu = margin * view.intrinsics.width, mv = margin * view.intrinsics.height;
  return pr.pixel.x() >= mu && pr.pixel.x() <= view.intrinsics.width - 1 - mu &&
         pr.pixel.y() >= mv && pr.pixel.y() <= view.intrinsics.height - 1 - mv;
}

// Points offset_m inside the ring, every spacing_m along it (vertices' neighbourhoods where the
// inward offset leaves the ring are skipped).
std::vector<Eigen::Vector2d> ShorePoints(const Ring2& ring, double offset_m, double spacing_m) {
  std::vector<Eigen::Vector2d> pts;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Eigen::Vector2d& a = ring[i];
    const Eigen::Vector2d& b = ring[(i + 1) % ring.size()];
    const double len = (b - a).norm();
    if (len <= 0.0) continue;
    const Eigen::Vector2d t = (b - a) / len, n(-t.y(), t.x());
    for (double s = 0.5 * std::fmod(len, spacing_m); s < len; s += spacing_m) {
      const Eigen::Vector2d on = a + s * t;
      for (const double side : {1.0, -1.0}) {
        const Eigen::Vector2d p = on + side * offset_m * n;
        if (PointInRing(ring, p)) {
          pts.push_back(p);
          break;
        }
      }
    }
  }
  return pts;
}

}  // namespace

PatrolPlan PlanPatrol(const Ring2& shoreline, double surface_up_m,
                      const std::vector<PatrolCamera>& cameras, const PatrolPlanOptions& options) {
  options.Check();
  if (shoreline.size() < 3) {
    throw std::invalid_argument("PlanPatrol: the shoreline needs at least 3 vertices, got " +
                                std::to_string(shoreline.size()));
  }
  if (cameras.empty()) throw std::invalid_argument("PlanPatrol: no cameras");
  int width = cameras[0].lens.width;
  const double spacing = options.candidate_spacing_m > 0.0 ? options.candidate_spacing_m
                                                           : 0.25 * width * options.gsd_m;
  const std::vector<Eigen::Vector2d> samples = GridInside(shoreline, options.sample_spacing_m);
  std::vector<Eigen::Vector2d> candidates = GridInside(shoreline, spacing);
  if (samples.empty() || candidates.empty()) {
    throw std::invalid_argument("PlanPatrol: the shoreline encloses no sample points");
  }
  const double min_down = std::sin(DegToRad(options.min_depression_deg));

  // For every candidate: each camera's pose and which samples it sees well.
  struct Candidate {
    Station station;
    std::vector<std::vector<bool>> seen;  // [camera][sample]
  };
  std::vector<Candidate> cands;
  for (const auto& t : candidates) {
    Candidate cand;
    cand.station.target_en = t;
    const Eigen::Vector3d target(t.x(), t.y(), surface_up_m);
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      const PatrolCamera& cam = cameras[c];
      AimResult aim = AimAtGroundPoint(cam.center_in_enu, cam.calibration.mount, cam.lens,
                                       cam.calibration.LensAt(0.5), target, options.gsd_m);
      if (aim.tilt_deg < cam.tilt_min_deg || aim.tilt_deg > cam.tilt_max_deg) continue;
      StationPose pose{static_cast<int>(c), aim.pan_deg, aim.tilt_deg, aim.zoom,
                       aim.achieved_gsd_m};
      const CameraView view = ViewFromCalibration(cam.center_in_enu, cam.lens, cam.calibration,
                                                  aim.pan_deg, aim.tilt_deg, aim.zoom);
      std::vector<bool> seen(samples.size(), false);
      for (std::size_t s = 0; s < samples.size(); ++s) {
        const Eigen::Vector3d p(samples[s].x(), samples[s].y(), surface_up_m);
        const Eigen::Vector3d d = p - cam.center_in_enu;
        if (-d.z() / d.norm() < min_down) continue;
        const double lateral_gsd = d.norm() / view.intrinsics.fx;
        if (lateral_gsd > options.max_gsd_factor * options.gsd_m) continue;
        // A pixel's footprint along the line of sight is the lateral one over sin(depression):
        // at grazing rays it is metres, and the monocular range (hence the mask's edge on the
        // map) is only as good as it.
        if (options.max_radial_gsd_m > 0.0 &&
            lateral_gsd * d.norm() / -d.z() > options.max_radial_gsd_m) {
          continue;
        }
        seen[s] = InsideMargins(view, p, options.image_margin);
      }
      cand.station.poses.push_back(pose);
      cand.seen.push_back(std::move(seen));
    }
    if (!cand.station.poses.empty()) cands.push_back(std::move(cand));
  }

  // Greedy cover of (camera, sample) pairs: each sample wants every camera (stereo).
  const std::size_t n = samples.size();
  std::vector<std::vector<bool>> covered(cameras.size(), std::vector<bool>(n, false));
  std::vector<bool> used(cands.size(), false);
  std::vector<int> chosen;
  const double pairs = static_cast<double>(n * cameras.size());
  while (static_cast<int>(chosen.size()) < options.max_stations) {
    int best = -1;
    double best_gain = 0.0;
    for (std::size_t i = 0; i < cands.size(); ++i) {
      if (used[i]) continue;
      double gain = 0.0;
      for (std::size_t p = 0; p < cands[i].station.poses.size(); ++p) {
        const int c = cands[i].station.poses[p].camera;
        for (std::size_t s = 0; s < n; ++s) gain += cands[i].seen[p][s] && !covered[c][s];
      }
      if (gain > best_gain) {
        best_gain = gain;
        best = static_cast<int>(i);
      }
    }
    if (best < 0 || best_gain / pairs < options.min_gain) break;
    used[best] = true;
    chosen.push_back(best);
    for (std::size_t p = 0; p < cands[best].station.poses.size(); ++p) {
      const int c = cands[best].station.poses[p].camera;
      for (std::size_t s = 0; s < n; ++s) {
        if (cands[best].seen[p][s]) covered[c][s] = true;
      }
    }
  }

  PatrolPlan plan;
  // Shore pass: one-camera stations zoomed for the radial footprint at the shore.
  if (options.shore_radial_gsd_m > 0.0) {
    const std::vector<Eigen::Vector2d> shore =
        ShorePoints(shoreline, options.shore_offset_m, options.shore_spacing_m);
    auto shore_seen = [&](const PatrolCamera& cam, const CameraView& view) {
      std::vector<bool> seen(shore.size(), false);
      for (std::size_t s = 0; s < shore.size(); ++s) {
        const Eigen::Vector3d p(shore[s].x(), shore[s].y(), surface_up_m);
        const Eigen::Vector3d d = p - cam.center_in_enu;
        if (-d.z() / d.norm() < min_down) continue;
        const double radial_gsd = d.norm() / view.intrinsics.fx * d.norm() / -d.z();
        if (radial_gsd > options.shore_radial_gsd_m) continue;
        seen[s] = InsideMargins(view, p, options.image_margin);
      }
      return seen;
    };
    std::vector<bool> shore_covered(shore.size(), false);
    for (const int i : chosen) {
      for (const StationPose& pose : cands[i].station.poses) {
        const PatrolCamera& cam = cameras[pose.camera];
        const std::vector<bool> seen =
            shore_seen(cam, ViewFromCalibration(cam.center_in_enu, cam.lens, cam.calibration,
                                                pose.pan_deg, pose.tilt_deg, pose.zoom));
        for (std::size_t s = 0; s < shore.size(); ++s)
          shore_covered[s] = shore_covered[s] || seen[s];
      }
    }
    // Candidates: every shore point, each camera alone, zoomed so the point's radial footprint
    // is 0.8 of the target (points beside it lie farther or nearer).
    std::vector<Candidate> shore_cands;
    for (const Eigen::Vector2d& t : shore) {
      const Eigen::Vector3d target(t.x(), t.y(), surface_up_m);
      for (std::size_t c = 0; c < cameras.size(); ++c) {
        const PatrolCamera& cam = cameras[c];
        const Eigen::Vector3d d = target - cam.center_in_enu;
        if (-d.z() / d.norm() < min_down) continue;
        const double lateral = 0.8 * options.shore_radial_gsd_m * -d.z() / d.norm();
        const AimResult aim = AimAtGroundPoint(cam.center_in_enu, cam.calibration.mount, cam.lens,
                                               cam.calibration.LensAt(0.5), target, lateral);
        if (aim.tilt_deg < cam.tilt_min_deg || aim.tilt_deg > cam.tilt_max_deg) continue;
        Candidate cand;
        cand.station.target_en = t;
        cand.station.shore = true;
        cand.station.poses.push_back(
            {static_cast<int>(c), aim.pan_deg, aim.tilt_deg, aim.zoom, aim.achieved_gsd_m});
        cand.seen.push_back(
            shore_seen(cam, ViewFromCalibration(cam.center_in_enu, cam.lens, cam.calibration,
                                                aim.pan_deg, aim.tilt_deg, aim.zoom)));
        shore_cands.push_back(std::move(cand));
      }
    }
    std::vector<bool> shore_used(shore_cands.size(), false);
    while (plan.shore_stations < options.max_shore_stations) {
      int best = -1;
      int best_gain = 0;
      for (std::size_t i = 0; i < shore_cands.size(); ++i) {
        if (shore_used[i]) continue;
        int gain = 0;
        for (std::size_t s = 0; s < shore.size(); ++s) {
          gain += shore_cands[i].seen[0][s] && !shore_covered[s] ? 1 : 0;
        }
        if (gain > best_gain) {
          best_gain = gain;
          best = static_cast<int>(i);
        }
      }
      if (best < 0) break;
      shore_used[best] = true;
      for (std::size_t s = 0; s < shore.size(); ++s) {
        shore_covered[s] = shore_covered[s] || shore_cands[best].seen[0][s];
      }
      chosen.push_back(static_cast<int>(cands.size()));
      cands.push_back(std::move(shore_cands[best]));
      ++plan.shore_stations;
    }
    const auto n_covered = std::count(shore_covered.begin(), shore_covered.end(), true);
    plan.shore_coverage = shore.empty() ? 0.0 : static_cast<double>(n_covered) / shore.size();
  }

  // Order: nearest neighbour in head travel, from the station with the smallest pan of camera 0.
  auto travel = [&](const Station& a, const Station& b) {
    double t = 0.0;
    for (const auto& pa : a.poses) {
      for (const auto& pb : b.poses) {
        if (pa.camera != pb.camera) continue;
        t += std::max(std::abs(std::remainder(pb.pan_deg - pa.pan_deg, 360.0)),
                      std::abs(pb.tilt_deg - pa.tilt_deg));
      }
    }
    return t;
  };
  std::vector<int> left = chosen;
  if (!left.empty()) {
    auto first = std::min_element(left.begin(), left.end(), [&](int a, int b) {
      return cands[a].station.poses.front().pan_deg < cands[b].station.poses.front().pan_deg;
    });
    std::vector<int> order = {*first};
    left.erase(first);
    while (!left.empty()) {
      const Station& cur = cands[order.back()].station;
      auto next = std::min_element(left.begin(), left.end(), [&](int a, int b) {
        return travel(cur, cands[a].station) < travel(cur, cands[b].station);
      });
      plan.travel_deg += travel(cur, cands[*next].station);
      order.push_back(*next);
      left.erase(next);
    }
    for (std::size_t k = 0; k < order.size(); ++k) {
      Station st = cands[order[k]].station;
      char name[32];
      std::snprintf(name, sizeof(name), "s%02zu", k + 1);
      st.name = name;
      plan.stations.push_back(std::move(st));
    }
  }
  int stereo = 0, any = 0;
  for (std::size_t s = 0; s < n; ++s) {
    int k = 0;
    for (const auto& cov : covered) k += cov[s] ? 1 : 0;
    stereo += k >= std::min<int>(2, static_cast<int>(cameras.size())) ? 1 : 0;
    any += k >= 1 ? 1 : 0;
  }
  plan.stereo_coverage = static_cast<double>(stereo) / n;
  plan.any_coverage = static_cast<double>(any) / n;
  return plan;
}

}  // namespace icewatch::measure
