#include "measure/shoreline_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace icewatch::measure {

void ShorelineFitOptions::Check() const {
  auto positive = [](double v, const char* field) {
    if (!(v > 0.0)) {
      throw std::invalid_argument(std::string("ShorelineFitOptions.") + field +
                                  ": must be > 0, got " + std::to_string(v));
    }
  };
  positive(sample_spacing_px, "sample_spacing_px");
  positive(search_sigmas, "search_sigmas");
  positive(min_search_px, "min_search_px");
  positive(refine_search_px, "refine_search_px");
  positive(min_step, "min_step");
  positive(azimuth_prior_deg, "azimuth_prior_deg");
  positive(depression_prior_deg, "depression_prior_deg");
  positive(roll_prior_deg, "roll_prior_deg");
  positive(pixel_sigma_px, "pixel_sigma_px");
  positive(huber_px, "huber_px");
  positive(max_correction_deg, "max_correction_deg");
  if (max_search_px < min_search_px) {
    throw std::invalid_argument("ShorelineFitOptions.max_search_px: must be >= min_search_px");
  }
  if (passes < 1 || passes > 10) {
    throw std::invalid_argument("ShorelineFitOptions.passes: must be in 1..10, got " +
                                std::to_string(passes));
  }
  if (min_samples < 3) {
    throw std::invalid_argument("ShorelineFitOptions.min_samples: must be >= 3, got " +
                                std::to_string(min_samples));
  }
}

namespace {

constexpr double kProfileStepPx = 0.5;
constexpr double kJacobianStepRad = 1e-5;

// A shoreline point as the current pose sees it.
struct ShorePoint {
  Eigen::Vector3d point_in_enu;
  Eigen::Vector2d pixel;
  Eigen::Vector2d normal;  // unit, image, from the surface side towards the land side
};

ViewAngles Perturbed(const ViewAngles& a, int k, double d) {
  ViewAngles p = a;
  if (k == 0) p.azimuth_rad += d;
  if (k == 1) p.depression_rad += d;
  if (k == 2) p.roll_rad += d;
  return p;
}

// The shoreline's points in the image, about spacing_px apart, each with its boundary normal.
std::vector<ShorePoint> ProjectShoreline(const CameraView& view, const Ring2& shoreline,
                                         double surface_up_m, double spacing_px, double margin_px) {
  std::vector<ShorePoint> out;
  const double ccw = SignedRingArea(shoreline) > 0.0 ? 1.0 : -1.0;
  const Eigen::Vector2d center = view.center_in_enu.head<2>();
  const double f = view.intrinsics.fx;
  Eigen::Vector2d last_kept(-1e9, -1e9);
  for (std::size_t i = 0; i < shoreline.size(); ++i) {
    const Eigen::Vector2d& a = shoreline[i];
    const Eigen::Vector2d& b = shoreline[(i + 1) % shoreline.size()];
    const double length = (b - a).norm();
    if (length < 1e-6) continue;
    const Eigen::Vector2d along = (b - a) / length;
    const Eigen::Vector2d inward = ccw * Eigen::Vector2d(-along.y(), along.x());
    for (double t = 0.0; t < length;) {
      const Eigen::Vector2d en = a + t * along;
      // Ground step for about spacing_px across the line of sight; denser where the shore runs
      // along it, then thinned in the image.
      const double range = std::max((en - center).norm(), 1.0);
      t += std::clamp(spacing_px * range / f, 0.02, 5.0);
      const Eigen::Vector3d p3(en.x(), en.y(), surface_up_m);
      const Projection p = PixelFromEnuPoint(view, p3);
      if (!p.ok() || !view.intrinsics.Contains(p.pixel, margin_px)) continue;
      if ((p.pixel - last_kept).norm() < spacing_px) continue;
      const Projection q = PixelFromEnuPoint(
          view,
          Eigen::Vector3d(en.x() + 0.5 * inward.x(), en.y() + 0.5 * inward.y(), surface_up_m));
      const Projection s = PixelFromEnuPoint(
          view, Eigen::Vector3d(en.x() + 0.5 * along.x(), en.y() + 0.5 * along.y(), surface_up_m));
      if (q.status == ProjectStatus::kBehindCamera || s.status == ProjectStatus::kBehindCamera) {
        continue;
      }
      const Eigen::Vector2d tangent = s.pixel - p.pixel;
      if (tangent.norm() < 1e-6) continue;
      Eigen::Vector2d normal(-tangent.y(), tangent.x());
      normal.normalize();
      if (normal.dot(p.pixel - q.pixel) < 0.0) normal = -normal;  // towards the land
      out.push_back({p3, p.pixel, normal});
      last_kept = p.pixel;
    }
  }
  return out;
}

Eigen::Vector3d Bilinear(const cv::Mat& image, const Eigen::Vector2d& px) {
  const int x0 = static_cast<int>(std::floor(px.x())), y0 = static_cast<int>(std::floor(px.y()));
  const double fx = px.x() - x0, fy = px.y() - y0;
  auto at = [&](int x, int y) {
    const cv::Vec3b& v =
        image.at<cv::Vec3b>(std::clamp(y, 0, image.rows - 1), std::clamp(x, 0, image.cols - 1));
    return Eigen::Vector3d(v[0], v[1], v[2]);
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
         fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

// Offset (px, along normal, + landward) of the surface/land step near the projected point;
// false if there is no clear step.
bool MeasureBoundary(const cv::Mat& image, const ShorePoint& sp, double search_px, double min_step,
                     double* offset_px) {
  // Surface colour from beyond the search window on the surface side: median per channel.
  std::vector<Eigen::Vector3d> ref;
  for (double s = -(2 * search_px + 6); s <= -(search_px + 4); s += 1.0) {
    ref.push_back(Bilinear(image, sp.pixel + s * sp.normal));
  }
  Eigen::Vector3d surface;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> v;
    v.reserve(ref.size());
    for (const auto& r : ref) v.push_back(r[c]);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    surface[c] = v[v.size() / 2];
  }
  // The reference must be one surface, not a mix with land or a second edge.
  std::vector<double> spread;
  spread.reserve(ref.size());
  for (const auto& r : ref) spread.push_back((r - surface).norm());
  std::nth_element(spread.begin(), spread.begin() + spread.size() / 2, spread.end());
  if (spread[spread.size() / 2] > 0.5 * min_step) return false;

  const int n = static_cast<int>(std::lround(2 * search_px / kProfileStepPx)) + 1;
  std::vector<Eigen::Vector3d> c(static_cast<std::size_t>(n));
  std::vector<double> d(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    c[i] = Bilinear(image, sp.pixel + (-search_px + i * kProfileStepPx) * sp.normal);
    d[i] = (c[i] - surface).norm();
  }
  int first = -1;
  for (int i = 0; i < n; ++i) {
    if (d[i] >= min_step) {
      first = i;
      break;
    }
  }
  if (first <= 4 || first >= n - 4) return false;  // no surface run before the step
  // The step's place: the centroid of the colour gradient around its largest value near the
  // first departure from the surface colour. Not a threshold on the colour distance: that moves
  // with the land's colour past the step (gravel, then grass) and with a slush margin before it.
  // The renderer (and a camera's sensor) samples a hard step into one pixel pair; the gradient
  // of the bilinear profile is flat between their centres, so its centroid is the midpoint.
  std::vector<double> g(static_cast<std::size_t>(n), 0.0);
  for (int i = 1; i + 1 < n; ++i) g[i] = (c[i + 1] - c[i - 1]).norm() / (2 * kProfileStepPx);
  // The step is the first gradient peak (from the surface side) of at least half the largest
  // one within 12 px past the departure: a wet or slush margin before the shore ramps its colour
  // over a metre or two (weaker) and is passed over; land texture far behind is not reached.
  const int span = static_cast<int>(std::lround(3.0 / kProfileStepPx));
  const int lo = std::max(1, first - span), hi = std::min(n - 2, first + 4 * span);
  double largest = 0.0;
  for (int i = lo; i <= hi; ++i) largest = std::max(largest, g[i]);
  int peak = -1;
  for (int i = lo; i <= hi && peak < 0; ++i) {
    if (g[i] >= 0.5 * largest && g[i] >= g[i - 1] && g[i] >= g[i + 1]) peak = i;
  }
  if (peak < 0) return false;
  const double floor = 0.5 * g[peak];
  const int half = static_cast<int>(std::lround(1.5 / kProfileStepPx));
  double sum = 0.0, moment = 0.0;
  for (int i = std::max(1, peak - half); i <= std::min(n - 2, peak + half); ++i) {
    const double wgt = std::max(0.0, g[i] - floor);
    sum += wgt;
    moment += wgt * i;
  }
  if (sum <= 0.0) return false;
  *offset_px = -search_px + (moment / sum) * kProfileStepPx;
  return true;
}

// Huber weight of a residual: 1 within huber_px, huber_px / |e| beyond, 0 beyond 4 huber_px.
double HuberWeight(double e, double huber_px) {
  e = std::abs(e);
  return e > 4 * huber_px ? 0.0 : (e <= huber_px ? 1.0 : huber_px / e);
}

// The first weights of the robust fit: each sample's offset against the median offset (a shift
// of the whole line, with a 50 % breakdown point). Started from plain least squares instead, a
// quarter of false steps on the surface side (ripples, reflections, a wake) drags the first
// solution several pixels off the true shore, and the Huber cut then drops the true samples.
std::vector<double> RobustStartWeights(const std::vector<double>& offsets, double huber_px) {
  std::vector<double> sorted = offsets;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::vector<double> w(offsets.size());
  for (std::size_t i = 0; i < offsets.size(); ++i) w[i] = HuberWeight(offsets[i] - median, huber_px);
  return w;
}

}  // namespace

ShorelineFitResult FitViewToShoreline(const cv::Mat& image, const CameraView& view,
                                      const Ring2& shoreline, double surface_up_m,
                                      const ShorelineFitOptions& options) {
  options.Check();
  if (image.empty() || image.type() != CV_8UC3) {
    throw std::invalid_argument("FitViewToShoreline: image must be a non-empty BGR image");
  }
  ShorelineFitResult res;
  res.angles = view.angles;
  if (shoreline.size() < 3) {
    res.reason = "shoreline has fewer than 3 vertices";
    return res;
  }
  const Eigen::Vector3d prior(DegToRad(options.azimuth_prior_deg),
                              DegToRad(options.depression_prior_deg),
                              DegToRad(options.roll_prior_deg));
  const Eigen::Matrix3d prior_info = prior.cwiseInverse().cwiseAbs2().asDiagonal();
  const double deg_px = view.intrinsics.fy * prior[1];  // one prior sigma of depression, px
  double search =
      std::clamp(options.search_sigmas * deg_px, options.min_search_px, options.max_search_px);
  CameraView current = view;
  Eigen::Vector3d total = Eigen::Vector3d::Zero();  // radians: azimuth, depression, roll
  Eigen::Matrix3d covariance = prior.cwiseAbs2().asDiagonal();
  const double sigma2 = options.pixel_sigma_px * options.pixel_sigma_px;
  for (int pass = 0; pass < options.passes; ++pass) {
    const std::vector<ShorePoint> points = ProjectShoreline(
        current, shoreline, surface_up_m, options.sample_spacing_px, 2 * search + 8);
    std::vector<Eigen::RowVector3d> jac;
    std::vector<double> obs;
    for (const ShorePoint& sp : points) {
      double offset = 0.0;
      if (!MeasureBoundary(image, sp, search, options.min_step, &offset)) continue;
      Eigen::RowVector3d j;
      bool ok = true;
      for (int k = 0; k < 3 && ok; ++k) {
        CameraView v = current;
        v.angles = Perturbed(current.angles, k, kJacobianStepRad);
        const Projection p = PixelFromEnuPoint(v, sp.point_in_enu);
        ok = p.status != ProjectStatus::kBehindCamera;
        j[k] = sp.normal.dot(p.pixel - sp.pixel) / kJacobianStepRad;
      }
      if (!ok) continue;
      jac.push_back(j);
      obs.push_back(offset);
    }
    res.samples = static_cast<int>(obs.size());
    if (res.samples < options.min_samples) {
      res.reason = "only " + std::to_string(res.samples) + " shoreline samples (need " +
                   std::to_string(options.min_samples) + ")";
      return res;
    }
    // Robust (Huber) least squares with the prior on the total correction, started from
    // weights against the median offset (RobustStartWeights).
    Eigen::Vector3d delta = Eigen::Vector3d::Zero();
    std::vector<double> w = RobustStartWeights(obs, options.huber_px);
    Eigen::Matrix3d a;
    for (int it = 0; it < 6; ++it) {
      a = prior_info;
      Eigen::Vector3d rhs = -(prior_info * total);
      for (std::size_t i = 0; i < obs.size(); ++i) {
        a += w[i] * jac[i].transpose() * jac[i] / sigma2;
        rhs += w[i] * jac[i].transpose() * obs[i] / sigma2;
      }
      delta = a.ldlt().solve(rhs);
      for (std::size_t i = 0; i < obs.size(); ++i) {
        w[i] = HuberWeight(obs[i] - jac[i].dot(delta), options.huber_px);
      }
    }
    double ss = 0.0, sw = 0.0;
    int used = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (w[i] <= 0.0) continue;
      const double e = obs[i] - jac[i].dot(delta);
      ss += w[i] * e * e;
      sw += w[i];
      ++used;
    }
    res.samples = used;
    res.rms_px = std::sqrt(ss / std::max(sw, 1e-9));
    const double inflate = std::max(1.0, res.rms_px / options.pixel_sigma_px);
    covariance = a.inverse() * inflate * inflate;
    total += delta;
    current.angles.azimuth_rad = view.angles.azimuth_rad + total[0];
    current.angles.depression_rad = view.angles.depression_rad + total[1];
    current.angles.roll_rad = view.angles.roll_rad + total[2];
    search = options.refine_search_px;
  }
  for (int k = 0; k < 3; ++k) {
    res.correction_deg[k] = RadToDeg(total[k]);
    res.sigma_deg[k] = RadToDeg(std::sqrt(covariance(k, k)));
  }
  if (res.samples < options.min_samples) {
    res.reason = "only " + std::to_string(res.samples) + " consistent shoreline samples";
    return res;
  }
  if (res.correction_deg.cwiseAbs().maxCoeff() > options.max_correction_deg) {
    res.reason = "implausible correction " +
                 std::to_string(res.correction_deg.cwiseAbs().maxCoeff()) + " deg";
    return res;
  }
  if (res.rms_px > 4 * options.pixel_sigma_px) {
    res.reason = "boundary residual rms " + std::to_string(res.rms_px) + " px";
    return res;
  }
  res.accepted = true;
  res.angles = current.angles;
  return res;
}

}  // namespace icewatch::measure
