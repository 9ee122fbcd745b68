#include "measure/area_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "measure/camera_model.h"
#include "measure/ptz_pose.h"
#include "measure/stereo.h"

namespace icewatch::measure {

void UnobservedOptions::Check() const {
  if (!(unanimous_margin >= 0.0 && unanimous_margin < 0.5)) {
    throw std::invalid_argument("UnobservedOptions.unanimous_margin: must be in [0, 0.5), got " +
                                std::to_string(unanimous_margin));
  }
  if (!(min_sigma_share >= 0.0 && min_sigma_share <= 0.5)) {
    throw std::invalid_argument("UnobservedOptions.min_sigma_share: must be in [0, 0.5], got " +
                                std::to_string(min_sigma_share));
  }
}

void EdgeUncertaintyOptions::Check() const {
  if (!(segmentation_px >= 0.0) || !std::isfinite(segmentation_px)) {
    throw std::invalid_argument("EdgeUncertaintyOptions.segmentation_px: must be >= 0, got " +
                                std::to_string(segmentation_px));
  }
  if (!(correlation_length_m > 0.0) || !std::isfinite(correlation_length_m)) {
    throw std::invalid_argument("EdgeUncertaintyOptions.correlation_length_m: must be > 0, got " +
                                std::to_string(correlation_length_m));
  }
}

namespace {

bool SameRaster(const IceMap& a, const IceMap& b) {
  return a.raster.size() == b.raster.size() && a.cell_m == b.cell_m &&
         (a.raster_origin_en - b.raster_origin_en).norm() < 1e-6;
}

struct Region {
  long cells = 0;
  long rim_ice = 0, rim = 0;  // rim contacts (a rim cell counts once per unobserved neighbour)
  long prev_ice = 0, prev_water = 0;
};

}  // namespace

UnobservedEstimate EstimateUnobserved(const IceMap& map, const IceMap* previous,
                                      const UnobservedOptions& options) {
  options.Check();
  UnobservedEstimate out;
  out.area_m2 = std::max(0.0, map.reservoir_area_m2 - map.observed_area_m2);
  if (map.raster.empty() || out.area_m2 <= 0.0) return out;
  const cv::Mat1b unobserved = map.raster == kCellUnobserved;
  cv::Mat1i labels;
  const int n = cv::connectedComponents(unobserved, labels, 8, CV_32S);
  if (n <= 1) return out;
  const bool prev_ok = previous != nullptr && SameRaster(map, *previous);
  std::vector<Region> regions(n);
  long total = 0;
  const int rows = map.raster.rows, cols = map.raster.cols;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int l = labels(r, c);
      if (l == 0) continue;
      Region& g = regions[l];
      ++g.cells;
      ++total;
      if (prev_ok) {
        const unsigned char p = previous->raster(r, c);
        g.prev_ice += p == kCellIce;
        g.prev_water += p == kCellWater;
      }
      for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if ((dr == 0 && dc == 0) || rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
          const unsigned char v = map.raster(rr, cc);
          if (v != kCellIce && v != kCellWater) continue;
          ++g.rim;
          g.rim_ice += v == kCellIce;
        }
      }
    }
  }
  if (total == 0) return out;
  const double cell_area = out.area_m2 / static_cast<double>(total);
  double variance = 0.0;
  for (int l = 1; l < n; ++l) {
    const Region& g = regions[l];
    if (g.cells == 0) continue;
    ++out.regions;
    const double area = g.cells * cell_area;
    double ice = 0.0, sigma = 0.0;
    if (g.rim == 0) {
      ice = 0.5 * area;
      sigma = 0.5 * area;
    } else {
      const double q = static_cast<double>(g.rim_ice) / static_cast<double>(g.rim);
      if (q <= options.unanimous_margin || q >= 1.0 - options.unanimous_margin) {
        ice = q >= 0.5 ? area : 0.0;
        sigma = options.min_sigma_share * area;
      } else {
        const double a_prev = (g.prev_ice + g.prev_water) * cell_area;
        const double a_rest = area - a_prev;
        ice = g.prev_ice * cell_area + q * a_rest;
        // One region's cells err together: their sigmas add.
        sigma = options.min_sigma_share * a_prev +
                std::max(std::sqrt(q * (1.0 - q)), options.min_sigma_share) * a_rest;
        out.from_previous_m2 += a_prev;
      }
    }
    out.ice_m2 += ice;
    variance += sigma * sigma;
  }
  out.sigma_m2 = std::sqrt(variance);
  return out;
}

namespace {

struct PreparedView {
  const IceObservation* obs = nullptr;
  Eigen::Matrix3d cam_from_enu;
  int group = 0;  // camera (views of one optical centre)
};

}  // namespace

AreaUncertainty EstimateAreaUncertainty(const IceMap& map,
                                        const std::vector<IceObservation>& observations,
                                        double surface_up_m, double random_sigma_m2,
                                        double unobserved_sigma_m2,
                                        const EdgeUncertaintyOptions& options) {
  options.Check();
  AreaUncertainty out;
  out.random_sigma_m2 = random_sigma_m2;
  out.unobserved_sigma_m2 = unobserved_sigma_m2;
  std::vector<PreparedView> views;
  std::vector<Eigen::Vector3d> centres;
  for (const IceObservation& o : observations) {
    if (o.mask.empty()) continue;
    o.error.Check();
    PreparedView v;
    v.obs = &o;
    ViewAngles a = o.view.angles;
    a.depression_rad += o.depression_correction_rad;
    v.cam_from_enu = EnuFromCam(a).transpose();
    v.group = -1;
    for (std::size_t g = 0; g < centres.size(); ++g) {
      if ((centres[g] - o.view.center_in_enu).norm() < 0.5) v.group = static_cast<int>(g);
    }
    if (v.group < 0) {
      v.group = static_cast<int>(centres.size());
      centres.push_back(o.view.center_in_enu);
    }
    views.push_back(v);
  }
  const double cell = map.cell_m;
  // A staircase of cell faces is 4/pi longer than the curve it follows (averaged over
  // directions).
  const double face_length = cell * M_PI / 4.0;
  std::map<std::pair<long, long>, double> tiles;  // sum of s_n x length per tile
  std::vector<double> normal_sigmas;
  const cv::Mat1b& raster = map.raster;
  for (int r = 1; r + 1 < raster.rows; ++r) {
    for (int c = 1; c + 1 < raster.cols; ++c) {
      if (raster(r, c) != kCellIce) continue;
      // Faces to water; the normal points from the ice to the water (east +x, north +y).
      Eigen::Vector2d normal = Eigen::Vector2d::Zero(), first = Eigen::Vector2d::Zero();
      int faces = 0;
      const unsigned char around[4] = {raster(r, c + 1), raster(r, c - 1), raster(r - 1, c),
                                       raster(r + 1, c)};
      const Eigen::Vector2d dirs[4] = {Eigen::Vector2d(1, 0), Eigen::Vector2d(-1, 0),
                                       Eigen::Vector2d(0, 1), Eigen::Vector2d(0, -1)};
      for (int k = 0; k < 4; ++k) {
        if (around[k] != kCellWater) continue;
        if (faces == 0) first = dirs[k];
        normal += dirs[k];
        ++faces;
      }
      if (faces == 0) continue;
      if (normal.norm() < 1e-9) normal = first;
      const Eigen::Vector2d g = map.CellCentre(r, c);
      // Per camera, the sharpest view whose mask covers the cell.
      std::vector<const PreparedView*> best(centres.size(), nullptr);
      for (const PreparedView& v : views) {
        const Intrinsics& in = v.obs->view.intrinsics;
        const Eigen::Vector3d& o = v.obs->view.center_in_enu;
        const Eigen::Vector3d pc = v.cam_from_enu * Eigen::Vector3d(g.x() - o.x(), g.y() - o.y(),
                                                                     surface_up_m - o.z());
        if (pc.z() <= 0.0) continue;
        const Eigen::Vector2d d = Distort(in, {pc.x() / pc.z(), pc.y() / pc.z()});
        const int u = static_cast<int>(std::lround(in.fx * d.x() + in.cx));
        const int w = static_cast<int>(std::lround(in.fy * d.y() + in.cy));
        if (u < 0 || w < 0 || u >= v.obs->mask.cols || w >= v.obs->mask.rows) continue;
        const unsigned char m = v.obs->mask(w, u);
        if (m != 1 && m != 2) continue;
        const PreparedView*& b = best[v.group];
        if (b == nullptr || in.fx > b->obs->view.intrinsics.fx) b = &v;
      }
      std::vector<EdgeView> edge_views;
      for (const PreparedView* v : best) {
        if (v == nullptr) continue;
        const IceObservation& o = *v->obs;
        const Eigen::Vector2d los = g - o.view.center_in_enu.head<2>();
        const double range = los.norm();
        const double height = o.view.center_in_enu.z() - surface_up_m;
        if (!(range > 0.0) || !(height > 0.0)) continue;
        EdgeView e;
        e.line_of_sight = los;
        e.sigma_lateral_m =
            LateralPrecision(range, DegToRad(o.error.bearing_deg),
                             std::hypot(o.error.col_px, options.segmentation_px),
                             o.view.intrinsics.fx);
        e.sigma_radial_m = RadialPrecision(
            range, height, DegToRad(o.error.depression_deg), o.view.intrinsics.fy,
            std::hypot(o.error.row_px, options.segmentation_px), o.error.height_m);
        edge_views.push_back(e);
      }
      const double length = faces * face_length;
      const double sn = edge_views.empty() ? INFINITY : EdgeNormalPrecision(normal, edge_views);
      if (!std::isfinite(sn)) {
        ++out.unseen_edge_cells;
        continue;
      }
      out.edge_length_m += length;
      normal_sigmas.push_back(sn);
      const auto key = std::make_pair(static_cast<long>(std::floor(g.x() / options.correlation_length_m)),
                                      static_cast<long>(std::floor(g.y() / options.correlation_length_m)));
      tiles[key] += sn * length;
    }
  }
  double variance = 0.0;
  for (const auto& [k, s] : tiles) variance += s * s;
  out.edge_sigma_m2 = std::sqrt(variance);
  if (!normal_sigmas.empty()) {
    auto mid = normal_sigmas.begin() + normal_sigmas.size() / 2;
    std::nth_element(normal_sigmas.begin(), mid, normal_sigmas.end());
    out.median_normal_sigma_m = *mid;
  }
  out.total_sigma_m2 = std::sqrt(out.edge_sigma_m2 * out.edge_sigma_m2 +
                                 random_sigma_m2 * random_sigma_m2 +
                                 unobserved_sigma_m2 * unobserved_sigma_m2);
  return out;
}

std::vector<IceObservation> PatrolObservations(const std::vector<StationResult>& stations,
                                               const std::vector<PipelineCamera>& cameras) {
  std::vector<IceObservation> obs;
  for (const auto& st : stations) {
    for (const auto& c : st.cameras) {
      IceObservation o;
      o.view = c.view;
      o.mask = c.mask;
      o.error = ErrorOf(cameras.at(c.camera), c);
      o.single_class = !c.segmentation.split;
      obs.push_back(std::move(o));
    }
  }
  return obs;
}

}  // namespace icewatch::measure
