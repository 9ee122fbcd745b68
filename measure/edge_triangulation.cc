#include "measure/edge_triangulation.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "measure/segmentation.h"
#include "measure/stereo.h"

namespace icewatch::measure {

void ViewErrorModel::Check() const {
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("ViewErrorModel.") + name + ": must be >= 0, got " +
                                  std::to_string(v));
    }
  };
  nonneg(bearing_deg, "bearing_deg");
  nonneg(depression_deg, "depression_deg");
  nonneg(col_px, "col_px");
  nonneg(row_px, "row_px");
  nonneg(height_m, "height_m");
}

void EdgeTriangulationOptions::Check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("EdgeTriangulationOptions.") + name +
                                  ": must be > 0, got " + std::to_string(v));
    }
  };
  positive(search_sigmas, "search_sigmas");
  positive(min_search_m, "min_search_m");
  positive(max_search_m, "max_search_m");
  positive(step_px, "step_px");
  positive(mask_sigma_px, "mask_sigma_px");
  positive(mask_sigma_along_rows_px, "mask_sigma_along_rows_px");
  positive(max_mono_disagreement_sigmas, "max_mono_disagreement_sigmas");
  if (!(min_gamma_deg >= 0.0 && min_gamma_deg < 90.0)) {
    throw std::invalid_argument("EdgeTriangulationOptions.min_gamma_deg: must be in [0, 90), got " +
                                std::to_string(min_gamma_deg));
  }
  if (max_search_m < min_search_m) {
    throw std::invalid_argument("EdgeTriangulationOptions.max_search_m: below min_search_m");
  }
}

Eigen::Matrix2d MonoPointCovariance(const CameraView& view, const ViewErrorModel& error,
                                    const Eigen::Vector2d& point_en, double surface_up_m) {
  const Eigen::Vector2d d = point_en - view.center_in_enu.head<2>();
  const double r = std::max(d.norm(), 1e-6);
  const Eigen::Vector2d u = d / r, n(-u.y(), u.x());
  const double h = std::max(view.center_in_enu.z() - surface_up_m, 1e-6);
  const double s_lat =
      LateralPrecision(r, DegToRad(error.bearing_deg), error.col_px, view.intrinsics.fx);
  const double s_rad = RadialPrecision(r, h, DegToRad(error.depression_deg), view.intrinsics.fy,
                                       error.row_px, error.height_m);
  return s_lat * s_lat * n * n.transpose() + s_rad * s_rad * u * u.transpose();
}

namespace {

// The fix is A's bearing line crossed with B's image edge. B contributes one constraint: the
// offset of the ground point along g = J^T m_b (J = d pixel_b / d ground, m_b the normal of B's
// image edge), with sigma_px from the edge location (col/row px) and B's pointing errors
// (bearing x fx, depression x fy) projected on m_b.
struct BConstraint {
  Eigen::Vector2d g = Eigen::Vector2d::Zero();  // px per metre
  double sigma_px = 1.0;
};

BConstraint ConstraintFromB(const CameraView& view_b, const ViewErrorModel& error_b,
                            const Eigen::Vector2d& point_en, double surface_up_m,
                            const Eigen::Vector2d& edge_normal_b) {
  const double r = (point_en - view_b.center_in_enu.head<2>()).norm();
  const double eps = std::max(1e-3, 1e-5 * r);
  auto project = [&](const Eigen::Vector2d& g) {
    return PixelFromEnuPoint(view_b, {g.x(), g.y(), surface_up_m}).pixel;
  };
  const Eigen::Vector2d p0 = project(point_en);
  Eigen::Matrix2d jac;
  jac.col(0) = (project(point_en + Eigen::Vector2d(eps, 0)) - p0) / eps;
  jac.col(1) = (project(point_en + Eigen::Vector2d(0, eps)) - p0) / eps;
  const Eigen::Vector2d m = edge_normal_b.normalized();
  const double fx = view_b.intrinsics.fx, fy = view_b.intrinsics.fy;
  BConstraint c;
  c.g = jac.transpose() * m;
  c.sigma_px = std::sqrt(std::pow(m.x() * error_b.col_px, 2) + std::pow(m.y() * error_b.row_px, 2) +
                         std::pow(m.x() * fx * DegToRad(error_b.bearing_deg), 2) +
                         std::pow(m.y() * fy * DegToRad(error_b.depression_deg), 2));
  c.sigma_px = std::max(c.sigma_px, 1e-6);
  return c;
}

// Information of A's bearing (lateral) and, optionally, A's monocular range (radial).
Eigen::Matrix2d InfoFromA(const CameraView& view_a, const ViewErrorModel& error_a,
                          const Eigen::Vector2d& point_en, double sigma_radial_m, bool radial) {
  const Eigen::Vector2d d = point_en - view_a.center_in_enu.head<2>();
  const double r = std::max(d.norm(), 1e-6);
  const Eigen::Vector2d u = d / r, n(-u.y(), u.x());
  const double s_lat =
      LateralPrecision(r, DegToRad(error_a.bearing_deg), error_a.col_px, view_a.intrinsics.fx);
  Eigen::Matrix2d info = n * n.transpose() / std::max(s_lat * s_lat, 1e-12);
  if (radial) info += u * u.transpose() / std::max(sigma_radial_m * sigma_radial_m, 1e-12);
  return info;
}

// Gaussian kernel half-width OpenCV uses for a float image (ksize = round(8 sigma + 1) | 1), plus
// a pixel of slack.
int KernelRadius(double sigma) { return (cvRound(sigma * 8 + 1) | 1) / 2 + 1; }

}  // namespace

MaskIndicator::MaskIndicator(const cv::Mat1b& mask, const EdgeTriangulationOptions& options)
    : cols_(mask.cols),
      rows_(mask.rows),
      sigma_x_(options.mask_sigma_along_rows_px),
      sigma_y_(options.mask_sigma_px) {
  options.Check();
  if (mask.empty()) {
    cols_ = rows_ = 0;
    return;
  }
  const double sigma_x = sigma_x_, sigma_y = sigma_y_;
  // Why tiles: the blur changes nothing where the mask is constant over the kernel's support,
  // and transitions cover a few percent of a frame; blurring only the tiles near one (each
  // from a patch with the kernel's full support, replicated only at the frame border) gives the
  // full-frame blur's values at a fraction of its cost (the 33-tap row kernel dominated).
  const int rx = KernelRadius(sigma_x), ry = KernelRadius(sigma_y);
  const int tw = (mask.cols + kTileW - 1) / kTileW, th = (mask.rows + kTileH - 1) / kTileH;
  // Per tile: the constant code of the mask over it, or -1 if it is not constant.
  tiles_x_ = tw;
  slot_.assign(static_cast<size_t>(tw) * th, 0);
  std::vector<int> code(static_cast<size_t>(tw) * th);
  for (int ty = 0; ty < th; ++ty) {
    const int y0 = ty * kTileH, y1 = std::min(mask.rows, y0 + kTileH);
    for (int tx = 0; tx < tw; ++tx) {
      const int x0 = tx * kTileW, x1 = std::min(mask.cols, x0 + kTileW);
      const unsigned char v = mask(y0, x0);
      bool same = true;
      for (int r = y0; r < y1 && same; ++r) {
        const unsigned char* m = mask.ptr(r);
        unsigned char diff = 0;
        for (int c = x0; c < x1; ++c) diff |= static_cast<unsigned char>(m[c] ^ v);
        same = diff == 0;
      }
      code[static_cast<size_t>(ty) * tw + tx] = same ? v : -1;
    }
  }
  // The tile dimensions exceed the kernel radii, so a tile's kernel support lies within its
  // 3x3 tile neighbourhood.
  CV_Assert(rx <= kTileW && ry <= kTileH);
  const cv::Rect frame(0, 0, mask.cols, mask.rows);
  auto constant_over = [&](const cv::Rect& rect, unsigned char v) {
    for (int r = rect.y; r < rect.y + rect.height; ++r) {
      const unsigned char* m = mask.ptr(r);
      unsigned char diff = 0;
      for (int c = rect.x; c < rect.x + rect.width; ++c) diff |= static_cast<unsigned char>(m[c] ^ v);
      if (diff != 0) return false;
    }
    return true;
  };
  // GaussianBlur's kernels for a float image, built once rather than per patch.
  const cv::Mat kernel_x = cv::getGaussianKernel(cvRound(sigma_x * 8 + 1) | 1, sigma_x, CV_32F);
  const cv::Mat kernel_y = cv::getGaussianKernel(cvRound(sigma_y * 8 + 1) | 1, sigma_y, CV_32F);
  cv::Mat2f both;
  for (int ty = 0; ty < th; ++ty) {
    for (int tx = 0; tx < tw; ++tx) {
      const int v = code[static_cast<size_t>(ty) * tw + tx];
      const cv::Rect tile(tx * kTileW, ty * kTileH, std::min(kTileW, mask.cols - tx * kTileW),
                          std::min(kTileH, mask.rows - ty * kTileH));
      const cv::Rect support =
          cv::Rect(tile.x - rx, tile.y - ry, tile.width + 2 * rx, tile.height + 2 * ry) & frame;
      bool uniform = v >= 0;
      bool neighbours_same = true;
      for (int dy = -1; dy <= 1 && uniform && neighbours_same; ++dy) {
        for (int dx = -1; dx <= 1 && neighbours_same; ++dx) {
          const int yy = ty + dy, xx = tx + dx;
          if (yy < 0 || xx < 0 || yy >= th || xx >= tw) continue;
          neighbours_same = code[static_cast<size_t>(yy) * tw + xx] == v;
        }
      }
      // A neighbour differs somewhere: whether within the kernel's reach needs a look.
      if (uniform && !neighbours_same) {
        uniform = constant_over(support, static_cast<unsigned char>(v));
      }
      if (uniform) {
        slot_[static_cast<size_t>(ty) * tw + tx] = -1 - v;
        continue;
      }
      const size_t patch = ice_.size() / (static_cast<size_t>(kTileW) * kTileH);
      slot_[static_cast<size_t>(ty) * tw + tx] = static_cast<int>(patch);
      ice_.resize((patch + 1) * kTileW * kTileH, 0.0f);
      valid_.resize((patch + 1) * kTileW * kTileH, 0.0f);
      // Ice and validity as the two channels of one patch: one blur.
      both.create(support.size());
      for (int r = 0; r < support.height; ++r) {
        const unsigned char* m = mask.ptr(support.y + r) + support.x;
        cv::Vec2f* pb = both[r];
        for (int c = 0; c < support.width; ++c) {
          pb[c] = cv::Vec2f(m[c] == kSegIce ? 1.0f : 0.0f,
                            (m[c] == kSegWater || m[c] == kSegIce) ? 1.0f : 0.0f);
        }
      }
      cv::sepFilter2D(both, both, CV_32F, kernel_x, kernel_y, cv::Point(-1, -1), 0,
                      cv::BORDER_REPLICATE);
      const int ox = tile.x - support.x, oy = tile.y - support.y;
      for (int r = 0; r < tile.height; ++r) {
        const cv::Vec2f* pb = both[oy + r] + ox;
        float* di = &ice_[(patch * kTileH + r) * kTileW];
        float* dv = &valid_[(patch * kTileH + r) * kTileW];
        for (int c = 0; c < tile.width; ++c) {
          dv[c] = pb[c][1];
          di[c] = pb[c][1] > 1e-3f ? pb[c][0] / pb[c][1] : 0.0f;
        }
      }
    }
  }
}

bool MaskIndicator::BuiltWith(const EdgeTriangulationOptions& options) const {
  return sigma_x_ == options.mask_sigma_along_rows_px && sigma_y_ == options.mask_sigma_px;
}

namespace {

float Bilinear(const MaskIndicator& m, bool ice_plane, const Eigen::Vector2d& p) {
  const int cols = m.cols(), rows = m.rows();
  const double x = std::clamp(p.x(), 0.0, cols - 1.0), y = std::clamp(p.y(), 0.0, rows - 1.0);
  const int x0 = std::min(static_cast<int>(x), cols - 2 < 0 ? 0 : cols - 2);
  const int y0 = std::min(static_cast<int>(y), rows - 2 < 0 ? 0 : rows - 2);
  const int x1 = std::min(x0 + 1, cols - 1), y1 = std::min(y0 + 1, rows - 1);
  const double fx = x - x0, fy = y - y0;
  return static_cast<float>(
      (1 - fy) * ((1 - fx) * m.At(ice_plane, x0, y0) + fx * m.At(ice_plane, x1, y0)) +
      fy * ((1 - fx) * m.At(ice_plane, x0, y1) + fx * m.At(ice_plane, x1, y1)));
}

// Unit normal of the edge in B's image at p (gradient of the smoothed indicator).
Eigen::Vector2d EdgeNormalAt(const MaskIndicator& ind, const Eigen::Vector2d& p) {
  const Eigen::Vector2d dx(1, 0), dy(0, 1);
  const Eigen::Vector2d grad(Bilinear(ind, true, p + dx) - Bilinear(ind, true, p - dx),
                             Bilinear(ind, true, p + dy) - Bilinear(ind, true, p - dy));
  return grad.norm() > 1e-9 ? Eigen::Vector2d(grad.normalized()) : Eigen::Vector2d(0, 1);
}

double HorizontalAzimuth(const Eigen::Vector3d& ray) { return std::atan2(ray.x(), ray.y()); }

struct Crossing {
  double t = 0.0;  // horizontal distance from A's foot along A's ray
  Eigen::Vector2d pixel_b;
};

// Walks A's ground line t in [t_lo, t_hi] through B's image and returns the ice/water crossing
// nearest to t_mono.
std::optional<Crossing> FindCrossing(const Eigen::Vector2d& foot_a, const Eigen::Vector2d& dir_a,
                                     double surface_up_m, double t_lo, double t_hi, double t_mono,
                                     const CameraView& view_b, const MaskIndicator& ind,
                                     double step_px) {
  // The rotation once per walk (PixelFromEnuPoint would rebuild it per sample).
  const Eigen::Matrix3d cam_from_enu = view_b.EnuFromCamRotation().transpose();
  auto project = [&](double t) -> std::optional<Eigen::Vector2d> {
    const Eigen::Vector2d g = foot_a + t * dir_a;
    const Eigen::Vector3d pc =
        cam_from_enu * (Eigen::Vector3d(g.x(), g.y(), surface_up_m) - view_b.center_in_enu);
    auto pixel = PixelFromCamPoint(view_b.intrinsics, pc);
    if (!pixel || !view_b.intrinsics.Contains(*pixel, 1.0)) return std::nullopt;
    return pixel;
  };
  std::optional<Crossing> best;
  double prev_t = 0.0, prev_f = 0.0;
  bool prev_ok = false;
  Eigen::Vector2d prev_px = Eigen::Vector2d::Zero();
  double t = t_lo;
  const double dt0 = std::max((t_hi - t_lo) * 1e-4, 1e-4);
  for (int guard = 0; guard < 100000 && t <= t_hi; ++guard) {
    const auto px = project(t);
    bool ok = false;
    double f = 0.0;
    if (px && Bilinear(ind, false, *px) > 0.98f) {
      ok = true;
      f = Bilinear(ind, true, *px) - 0.5;
    }
    if (ok && prev_ok && (f > 0) != (prev_f > 0)) {
      const double s = prev_f / (prev_f - f);
      const double tc = prev_t + s * (t - prev_t);
      if (!best || std::abs(tc - t_mono) < std::abs(best->t - t_mono)) {
        best = Crossing{tc, prev_px + s * (*px - prev_px)};
      }
    }
    // Adaptive step: about step_px in B's image (perspective compresses range unevenly);
    // coarse steps where the line is outside B's image.
    double dt = (t_hi - t_lo) / 256.0;
    if (px) {
      const auto px2 = project(t + dt0);
      if (px2) {
        const double dpix = (*px2 - *px).norm();
        if (dpix > 1e-9) dt = std::max(dt0 * step_px / dpix, 1e-4);
      }
      prev_px = *px;
    }
    prev_ok = ok;
    prev_f = f;
    prev_t = t;
    t += std::min(dt, (t_hi - t_lo) / 4.0);
  }
  if (best) {
    const auto p = project(best->t);
    if (p) best->pixel_b = *p;
  }
  return best;
}

void CheckMaskSize(const char* what, int cols, int rows, bool empty, const CameraView& view_b) {
  if (!empty && (cols != view_b.intrinsics.width || rows != view_b.intrinsics.height)) {
    throw std::invalid_argument(std::string("TriangulateEdge: ") + what + " is " +
                                std::to_string(cols) + "x" + std::to_string(rows) +
                                ", camera B image is " + std::to_string(view_b.intrinsics.width) +
                                "x" + std::to_string(view_b.intrinsics.height));
  }
}

}  // namespace

TriangulatedEdge TriangulateEdge(const std::vector<EdgePolyline>& edges_a, const CameraView& view_a,
                                 const ViewErrorModel& error_a, const CameraView& view_b,
                                 const ViewErrorModel& error_b, const cv::Mat1b& mask_b,
                                 double surface_up_m, const EdgeTriangulationOptions& options) {
  CheckMaskSize("mask_b", mask_b.cols, mask_b.rows, mask_b.empty(), view_b);
  return TriangulateEdge(edges_a, view_a, error_a, view_b, error_b, MaskIndicator(mask_b, options),
                         surface_up_m, options);
}

TriangulatedEdge TriangulateEdge(const std::vector<EdgePolyline>& edges_a, const CameraView& view_a,
                                 const ViewErrorModel& error_a, const CameraView& view_b,
                                 const ViewErrorModel& error_b, const MaskIndicator& ind,
                                 double surface_up_m, const EdgeTriangulationOptions& options) {
  options.Check();
  error_a.Check();
  error_b.Check();
  CheckMaskSize("the mask indicator", ind.cols(), ind.rows(), ind.empty(), view_b);
  if (!ind.empty() && !ind.BuiltWith(options)) {
    throw std::invalid_argument(
        "TriangulateEdge: the mask indicator was built with other mask_sigma_px / "
        "mask_sigma_along_rows_px than the options");
  }
  TriangulatedEdge out;
  const bool have_b = !ind.empty();
  const Eigen::Vector2d foot_a = view_a.center_in_enu.head<2>();
  const Eigen::Vector2d foot_b = view_b.center_in_enu.head<2>();
  const double h_a = view_a.center_in_enu.z() - surface_up_m;
  const double sig_a =
      std::hypot(DegToRad(error_a.bearing_deg), error_a.col_px / view_a.intrinsics.fx);
  const double sig_b =
      std::hypot(DegToRad(error_b.bearing_deg), error_b.col_px / view_b.intrinsics.fx);
  const double min_gamma = DegToRad(options.min_gamma_deg);
  std::vector<double> corrections, correction_weights;

  for (const EdgePolyline& poly : edges_a) {
    std::vector<TriangulatedEdgePoint> line;
    for (size_t i = 0; i < poly.points.size(); ++i) {
      const Eigen::Vector2d pixel(poly.points[i].x, poly.points[i].y);
      const double conf = i < poly.confidence.size() ? poly.confidence[i] : 1.0;
      const Eigen::Vector3d ray_a = EnuRayFromPixel(view_a, pixel);
      const GroundHit hit = IntersectSurface(view_a.center_in_enu, ray_a, surface_up_m);
      if (!hit.ok()) {
        ++out.dropped_points;
        continue;
      }
      TriangulatedEdgePoint p;
      p.pixel_a = pixel;
      p.confidence = conf;
      const Eigen::Vector2d mono = hit.point_in_enu.head<2>();
      const Eigen::Vector2d dir_a = (mono - foot_a).normalized();
      p.mono_range_m = (mono - foot_a).norm();
      const double sigma_mono =
          RadialPrecision(p.mono_range_m, h_a, DegToRad(error_a.depression_deg),
                          view_a.intrinsics.fy, error_a.row_px, error_a.height_m);
      const double half = std::clamp(options.search_sigmas * sigma_mono, options.min_search_m,
                                     options.max_search_m);
      bool stereo = false;
      if (have_b) {
        const auto crossing =
            FindCrossing(foot_a, dir_a, surface_up_m, std::max(p.mono_range_m - half, 0.5),
                         p.mono_range_m + half, p.mono_range_m, view_b, ind, options.step_px);
        if (crossing) {
          Eigen::Vector2d fix;
          bool ok = false;
          double gamma = 0.0;
          Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
          const Eigen::Vector3d ray_b = EnuRayFromPixel(view_b, crossing->pixel_b);
          if (options.method == TriangulationMethod::kExactRays) {
            const RayIntersection x =
                IntersectGroundRays({{foot_a, HorizontalAzimuth(ray_a), sig_a},
                                     {foot_b, HorizontalAzimuth(ray_b), sig_b}},
                                    IntersectOptions{min_gamma, 0.0});
            ok = x.ok;
            fix = x.point_en;
            cov = x.covariance;
            gamma = x.gamma_rad;
          } else {
            // The study's pixel yaw ignores the depression: yaw = azimuth + atan((u-u0)/fx).
            const double yaw_a =
                view_a.angles.azimuth_rad +
                std::atan((pixel.x() - view_a.intrinsics.cx) / view_a.intrinsics.fx);
            const double yaw_b =
                view_b.angles.azimuth_rad +
                std::atan((crossing->pixel_b.x() - view_b.intrinsics.cx) / view_b.intrinsics.fx);
            const Eigen::Vector2d base = foot_b - foot_a;
            const Eigen::Vector2d da(std::sin(yaw_a), std::cos(yaw_a));
            const Eigen::Vector2d db(std::sin(yaw_b), std::cos(yaw_b));
            const double side_a = base.x() * da.y() - base.y() * da.x();
            const double side_b = base.x() * db.y() - base.y() * db.x();
            if (side_a * side_b > 0) {
              const double alpha = std::acos(std::clamp(base.normalized().dot(da), -1.0, 1.0));
              const double beta = std::acos(std::clamp((-base).normalized().dot(db), -1.0, 1.0));
              const LawOfSinesResult ls = LawOfSines(base.norm(), alpha, beta, min_gamma);
              if (ls.ok) {
                ok = true;
                fix = foot_a + ls.range_from_first_m * da;
                gamma = ls.gamma_rad;
                const RayIntersection x = IntersectGroundRays(
                    {{foot_a, yaw_a, sig_a}, {foot_b, yaw_b, sig_b}}, IntersectOptions{0.0, 0.0});
                cov = x.ok ? x.covariance : Eigen::Matrix2d::Identity() * 1e6;
              }
            }
          }
          if (ok) {
            const double r_stereo = (fix - foot_a).norm();
            if (std::abs(r_stereo - p.mono_range_m) <=
                std::max(options.max_mono_disagreement_sigmas * sigma_mono, options.min_search_m)) {
              stereo = true;
              p.source = EdgePointSource::kStereo;
              p.pixel_b = crossing->pixel_b;
              p.stereo_range_m = r_stereo;
              p.gamma_deg = RadToDeg(gamma);
              const BConstraint cb = ConstraintFromB(view_b, error_b, fix, surface_up_m,
                                                     EdgeNormalAt(ind, crossing->pixel_b));
              const Eigen::Vector2d dir = (fix - foot_a) / std::max(r_stereo, 1e-9);
              // Sigma of the stereo range along A's ray (B's constraint projected on it).
              const double sigma_stereo = cb.sigma_px / std::max(std::abs(cb.g.dot(dir)), 1e-12);
              const bool fuse =
                  options.fuse_mono_range && options.method == TriangulationMethod::kExactRays;
              Eigen::Matrix2d info = InfoFromA(view_a, error_a, fix, sigma_mono, fuse) +
                                     cb.g * cb.g.transpose() / (cb.sigma_px * cb.sigma_px);
              if (options.method == TriangulationMethod::kLawOfSines) {
                p.point_en = fix;
                p.covariance = cov;
              } else {
                double t = r_stereo;
                if (fuse) {
                  // Inverse-variance blend of the two ranges along A's ray: where the edge faces
                  // both cameras B's row is weak and A's own (anchored) range carries it.
                  const double wm = 1.0 / std::max(sigma_mono * sigma_mono, 1e-12);
                  const double ws = 1.0 / std::max(sigma_stereo * sigma_stereo, 1e-12);
                  t = (wm * p.mono_range_m + ws * r_stereo) / (wm + ws);
                }
                p.point_en = foot_a + t * dir;
                p.covariance = info.inverse();
              }
              corrections.push_back(std::atan2(h_a, r_stereo) - std::atan2(h_a, p.mono_range_m));
              correction_weights.push_back(1.0 / std::max(sigma_stereo * sigma_stereo, 1e-12));
            }
          }
        }
      }
      if (!stereo) {
        if (!options.allow_mono_fallback) {
          ++out.dropped_points;
          continue;
        }
        p.source = EdgePointSource::kMono;
        p.point_en = mono;
        p.covariance = MonoPointCovariance(view_a, error_a, mono, surface_up_m);
      }
      const double tr = std::max(p.covariance.trace(), 1e-12);
      p.weight = std::max(conf, 1e-3) / tr;
      (stereo ? out.stereo_points : out.mono_points)++;
      line.push_back(p);
    }
    if (!line.empty()) out.polylines.push_back(std::move(line));
  }
  if (!corrections.empty()) {
    // Weighted median: the best-conditioned anchors (edge oblique to B) dominate.
    std::vector<size_t> order(corrections.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t x, size_t y) { return corrections[x] < corrections[y]; });
    double total = 0.0;
    for (double w : correction_weights) total += w;
    double acc = 0.0;
    for (size_t i : order) {
      acc += correction_weights[i];
      if (acc >= 0.5 * total) {
        out.depression_correction_a_rad = corrections[i];
        break;
      }
    }
    out.correction_samples = static_cast<int>(corrections.size());
  }
  return out;
}

}  // namespace icewatch::measure
