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
  if (!(segmentation_px >= 0.0 && segmentation_px <= 10.0)) {
    throw std::invalid_argument("EdgeUncertaintyOptions.segmentation_px: must be in [0, 10], got " +
                                std::to_string(segmentation_px));
  }
  if (!(evidence_grid_m > 0.0) || !std::isfinite(evidence_grid_m)) {
    throw std::invalid_argument("EdgeUncertaintyOptions.evidence_grid_m: must be > 0, got " +
                                std::to_string(evidence_grid_m));
  }
  if (!(evidence_edge_sigmas > 0.0) || !std::isfinite(evidence_edge_sigmas)) {
    throw std::invalid_argument("EdgeUncertaintyOptions.evidence_edge_sigmas: must be > 0, got " +
                                std::to_string(evidence_edge_sigmas));
  }
  if (evidence_pure_px < 1) {
    throw std::invalid_argument("EdgeUncertaintyOptions.evidence_pure_px: must be >= 1, got " +
                                std::to_string(evidence_pure_px));
  }
  fusion.Check();
}

nlohmann::json AreaUncertainty::Json() const {
  return {{"edge_length_m", edge_length_m},
          {"edge_sigma_m2", edge_sigma_m2},
          {"median_edge_normal_sigma_m", median_normal_sigma_m},
          {"unseen_edge_cells", unseen_edge_cells},
          {"edge_views", edge_views},
          {"random_sigma_m2", random_sigma_m2},
          {"unobserved_sigma_m2", unobserved_sigma_m2},
          {"contested_area_m2", contested_area_m2},
          {"contested_regions", contested_regions},
          {"contested_sigma_m2", contested_sigma_m2},
          {"total_sigma_m2", total_sigma_m2}};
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
  double height_m = 0.0;           // above the surface
  double vote_row_px = 0.0;        // as BuildIceMap weighs the view
  double vote_scale = 1.0;
  double bearing_rad = 0.0, depression_rad = 0.0;
};

// Where a view sees the ground point g (surface height), and what it is there.
struct ViewSample {
  bool ok = false;
  int u = 0, w = 0;
  double range_m = 0.0;
  Eigen::Vector2d los = Eigen::Vector2d::UnitY();  // horizontal unit, camera -> g
  unsigned char label = 0;
};

ViewSample Sample(const PreparedView& v, const Eigen::Vector2d& g, double surface_up_m,
                  double max_range_m) {
  ViewSample s;
  const Intrinsics& in = v.obs->view.intrinsics;
  const Eigen::Vector3d& o = v.obs->view.center_in_enu;
  const Eigen::Vector2d d2 = g - o.head<2>();
  s.range_m = d2.norm();
  if (!(s.range_m > 0.0) || s.range_m > max_range_m) return s;
  const Eigen::Vector3d pc =
      v.cam_from_enu * Eigen::Vector3d(d2.x(), d2.y(), surface_up_m - o.z());
  if (pc.z() <= 0.0) return s;
  const double x = pc.x() / pc.z(), y = pc.y() / pc.z();
  // Far outside the field of view the distortion polynomial folds back: not this view's.
  if (std::abs(x) * in.fx > 1.5 * in.width || std::abs(y) * in.fy > 1.5 * in.height) return s;
  const Eigen::Vector2d d = Distort(in, {x, y});
  s.u = static_cast<int>(std::lround(in.fx * d.x() + in.cx));
  s.w = static_cast<int>(std::lround(in.fy * d.y() + in.cy));
  if (s.u < 0 || s.w < 0 || s.u >= v.obs->MaskCols() || s.w >= v.obs->MaskRows()) return s;
  s.label = v.obs->Label(s.w, s.u);
  s.los = d2 / s.range_m;
  s.ok = s.label == 1 || s.label == 2;
  return s;
}

// The view's label is the same on every pixel within r of (u, w).
bool Pure(const IceObservation& mask, int u, int w, int r) {
  const unsigned char l = mask.Label(w, u);
  for (int dw = -r; dw <= r; dw += r) {
    for (int du = -r; du <= r; du += r) {
      const int uu = std::clamp(u + du, 0, mask.MaskCols() - 1),
                ww = std::clamp(w + dw, 0, mask.MaskRows() - 1);
      if (mask.Label(ww, uu) != l) return false;
    }
  }
  return true;
}

// A view's coefficients of the area change per unit of each of its errors (m2 per rad, per px,
// per m), summed over the boundary it carries with its share of the fused edge.
struct ViewCoefficients {
  double bearing = 0.0, depression = 0.0, segmentation = 0.0, height = 0.0;
  bool used = false;
};

std::vector<PreparedView> PrepareViews(const std::vector<IceObservation>& observations,
                                       double surface_up_m, const IceMapOptions& fusion) {
  std::vector<PreparedView> views;
  for (const IceObservation& o : observations) {
    if (!o.HasMask()) continue;
    o.error.Check();
    PreparedView v;
    v.obs = &o;
    ViewAngles a = o.view.angles;
    a.depression_rad += o.depression_correction_rad;
    v.cam_from_enu = EnuFromCam(a).transpose();
    v.height_m = o.view.center_in_enu.z() - surface_up_m;
    if (!(v.height_m > 0.0)) continue;
    v.vote_row_px = std::hypot(o.error.row_px, fusion.vote_resolution_px);
    v.vote_scale = o.single_class ? fusion.single_class_vote_weight : 1.0;
    v.bearing_rad = DegToRad(o.error.bearing_deg);
    v.depression_rad = DegToRad(o.error.depression_deg);
    views.push_back(v);
  }
  return views;
}

// BuildIceMap's weight of a view's vote at range r.
double VoteWeight(const PreparedView& v, double r) {
  const IceObservation& o = *v.obs;
  const double s_rad = RadialPrecision(r, v.height_m, v.depression_rad, o.view.intrinsics.fy,
                                       v.vote_row_px, o.error.height_m);
  return v.vote_scale / std::max(s_rad * s_rad, 1e-6);
}

// The boundary: each view's share of the fused edge and its errors' area coefficients (fills
// the edge_* fields and median_normal_sigma_m).
void EdgeTerm(const IceMap& map, const std::vector<PreparedView>& views, double surface_up_m,
              const EdgeUncertaintyOptions& options, AreaUncertainty* result) {
  AreaUncertainty& out = *result;
  const IceMapOptions& fusion = options.fusion;
  const double cell = map.cell_m;
  // A staircase of cell faces is 4/pi longer than the curve it follows (averaged over
  // directions).
  const double face_length = cell * M_PI / 4.0;
  std::vector<ViewCoefficients> coef(views.size());
  std::vector<double> normal_sigmas;
  const cv::Mat1b& raster = map.raster;
  struct Vote {
    std::size_t view;
    double w, c_bearing, c_depression, c_segmentation, c_height;
  };
  std::vector<Vote> votes;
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
      // The signed terms are fluxes through the cell's faces (the staircase's flux of a smooth
      // field is the curve's: divergence theorem); the mask offset's footprint is not signed and
      // takes the staircase's mean length along the faces' mean normal.
      const Eigen::Vector2d face_sum = normal * cell;
      if (normal.norm() < 1e-9) normal = first;
      normal.normalize();
      const Eigen::Vector2d g = map.CellCentre(r, c);
      votes.clear();
      double total_w = 0.0;
      for (std::size_t i = 0; i < views.size(); ++i) {
        const PreparedView& v = views[i];
        const ViewSample s = Sample(v, g, surface_up_m, fusion.max_range_m);
        if (!s.ok) continue;
        const Intrinsics& in = v.obs->view.intrinsics;
        const double rr = s.range_m, h = v.height_m;
        const Eigen::Vector2d across(-s.los.y(), s.los.x());
        Vote vt;
        vt.view = i;
        vt.w = VoteWeight(v, rr);
        vt.c_bearing = face_sum.dot(across) * rr;
        vt.c_depression = face_sum.dot(s.los) * rr * rr / h;
        vt.c_height = face_sum.dot(s.los) * rr / h;
        vt.c_segmentation = std::hypot(normal.dot(across) * rr / in.fx,
                                       normal.dot(s.los) * rr * rr / (h * in.fy));
        votes.push_back(vt);
        total_w += vt.w;
      }
      if (votes.empty() || !(total_w > 0.0)) {
        ++out.unseen_edge_cells;
        continue;
      }
      const double length = faces * face_length;
      out.edge_length_m += length;
      double sn2 = 0.0;
      for (const Vote& vt : votes) {
        const PreparedView& v = views[vt.view];
        const double share = vt.w / total_w;
        ViewCoefficients& k = coef[vt.view];
        k.used = true;
        k.bearing += share * vt.c_bearing;
        k.depression += share * vt.c_depression;
        k.height += share * vt.c_height;
        k.segmentation += share * vt.c_segmentation * length;
        // The fused edge's own normal sigma here (per metre of edge: the flux over its length).
        const double per_m = 1.0 / std::max(face_sum.norm(), 1e-9);
        const double e_b = v.bearing_rad * vt.c_bearing * per_m,
                     e_d = v.depression_rad * vt.c_depression * per_m,
                     e_s = options.segmentation_px * vt.c_segmentation,
                     e_h = v.obs->error.height_m * vt.c_height * per_m;
        sn2 += share * share * (e_b * e_b + e_d * e_d + e_s * e_s + e_h * e_h);
      }
      normal_sigmas.push_back(std::sqrt(sn2));
    }
  }
  double variance = 0.0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const ViewCoefficients& k = coef[i];
    if (!k.used) continue;
    ++out.edge_views;
    const double b = views[i].bearing_rad * k.bearing, d = views[i].depression_rad * k.depression,
                 s = options.segmentation_px * k.segmentation,
                 h = views[i].obs->error.height_m * k.height;
    variance += b * b + d * d + s * s + h * h;
  }
  out.edge_sigma_m2 = std::sqrt(variance);
  if (!normal_sigmas.empty()) {
    auto mid = normal_sigmas.begin() + normal_sigmas.size() / 2;
    std::nth_element(normal_sigmas.begin(), mid, normal_sigmas.end());
    out.median_normal_sigma_m = *mid;
  }
}

// Weak evidence: the views' pure decisions against the map, away from its edge (fills the
// contested_* fields).
void WeakEvidenceTerm(const IceMap& map, const std::vector<PreparedView>& views,
                      double surface_up_m, const EdgeUncertaintyOptions& options,
                      AreaUncertainty* result) {
  AreaUncertainty& out = *result;
  const IceMapOptions& fusion = options.fusion;
  const cv::Mat1b& raster = map.raster;
  const double cell = map.cell_m;
  if (!raster.empty() && !views.empty()) {
    cv::Mat1b not_boundary(raster.size(), static_cast<unsigned char>(255));
    for (int r = 0; r < raster.rows; ++r) {
      for (int c = 0; c < raster.cols; ++c) {
        const unsigned char v = raster(r, c);
        if (v != kCellIce && v != kCellWater) continue;
        const unsigned char other = v == kCellIce ? kCellWater : kCellIce;
        if ((c + 1 < raster.cols && raster(r, c + 1) == other) ||
            (r + 1 < raster.rows && raster(r + 1, c) == other) || (c > 0 && raster(r, c - 1) == other) ||
            (r > 0 && raster(r - 1, c) == other)) {
          not_boundary(r, c) = 0;
        }
      }
    }
    cv::Mat1f to_edge;
    cv::distanceTransform(not_boundary, to_edge, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    const int step = std::max(1, static_cast<int>(std::lround(options.evidence_grid_m / cell)));
    const int grows = (raster.rows + step - 1) / step, gcols = (raster.cols + step - 1) / step;
    cv::Mat1b contested(grows, gcols, static_cast<unsigned char>(0));
    cv::Mat1f minority(grows, gcols, 0.0f);
    cv::Mat1f sample_area(grows, gcols, 0.0f);
    const double square = (step * cell) * (step * cell);
    for (int gr = 0; gr < grows; ++gr) {
      for (int gc = 0; gc < gcols; ++gc) {
        const int r = std::min(gr * step + step / 2, raster.rows - 1);
        const int c = std::min(gc * step + step / 2, raster.cols - 1);
        const unsigned char v = raster(r, c);
        if (v != kCellIce && v != kCellWater) continue;
        const unsigned char map_label = v == kCellIce ? 2 : 1;
        const Eigen::Vector2d g = map.CellCentre(r, c);
        const double d_edge = to_edge(r, c) * cell;
        // Pure decisions for and against the map's class, split frames and one-class frames
        // apart: a one-class frame decided its whole ROI from its median, so it cannot show the
        // minority class (finding 25) and says nothing against a split frame here; one-class
        // frames count only where no split frame decides. Each frame counts once: its class is
        // as likely right at any range (its pure pixels are not mixed), whatever its geometric
        // precision.
        int agree[2] = {0, 0}, against[2] = {0, 0};  // [0] split frames, [1] one-class frames
        for (const PreparedView& pv : views) {
          const ViewSample s = Sample(pv, g, surface_up_m, fusion.max_range_m);
          if (!s.ok || !Pure(*pv.obs, s.u, s.w, options.evidence_pure_px)) continue;
          const int kind = pv.obs->single_class ? 1 : 0;
          if (s.label == map_label) {
            ++agree[kind];
            continue;
          }
          const IceObservation& o = *pv.obs;
          const double s_lat = LateralPrecision(s.range_m, pv.bearing_rad, o.error.col_px,
                                                o.view.intrinsics.fx);
          const double s_rad = RadialPrecision(s.range_m, pv.height_m, pv.depression_rad,
                                               o.view.intrinsics.fy, o.error.row_px,
                                               o.error.height_m);
          if (d_edge > options.evidence_edge_sigmas * std::hypot(s_lat, s_rad)) ++against[kind];
        }
        const int kind = agree[0] + against[0] > 0 ? 0 : 1;
        const double w_agree = agree[kind], w_against = against[kind];
        if (!(w_against > 0.0)) continue;
        contested(gr, gc) = 255;
        minority(gr, gc) = static_cast<float>(w_against / (w_agree + w_against));
        sample_area(gr, gc) = static_cast<float>(square);
      }
    }
    cv::Mat1i labels;
    const int n = cv::connectedComponents(contested, labels, 8, CV_32S);
    std::vector<double> region_sigma(std::max(n, 1), 0.0);
    for (int gr = 0; gr < grows; ++gr) {
      for (int gc = 0; gc < gcols; ++gc) {
        const int l = labels(gr, gc);
        if (l == 0) continue;
        const double q = std::min(1.0, static_cast<double>(minority(gr, gc)));
        out.contested_area_m2 += sample_area(gr, gc);
        // The map took the majority: wrong by the whole square with probability q.
        region_sigma[l] += std::sqrt(q) * sample_area(gr, gc);
      }
    }
    double v2 = 0.0;
    for (int l = 1; l < n; ++l) {
      if (region_sigma[l] > 0.0) ++out.contested_regions;
      v2 += region_sigma[l] * region_sigma[l];
    }
    out.contested_sigma_m2 = std::sqrt(v2);
  }
}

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
  const std::vector<PreparedView> views = PrepareViews(observations, surface_up_m, options.fusion);
  EdgeTerm(map, views, surface_up_m, options, &out);
  WeakEvidenceTerm(map, views, surface_up_m, options, &out);
  out.total_sigma_m2 = std::sqrt(out.edge_sigma_m2 * out.edge_sigma_m2 +
                                 random_sigma_m2 * random_sigma_m2 +
                                 unobserved_sigma_m2 * unobserved_sigma_m2 +
                                 out.contested_sigma_m2 * out.contested_sigma_m2);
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
      o.packed_mask = c.packed_mask;
      o.error = ErrorOf(cameras.at(c.camera), c);
      o.single_class = !c.segmentation.split;
      obs.push_back(std::move(o));
    }
  }
  return obs;
}

}  // namespace icewatch::measure
