#include "sim/skyline.h"

#include <cstdint>

namespace icewatch::sim {
namespace {

double Hash01(std::int64_t ix, std::int64_t iy, unsigned seed) {
  std::uint64_t z = static_cast<std::uint64_t>(ix) * 0x9E3779B97F4A7C15ULL ^
                    static_cast<std::uint64_t>(iy) * 0xC2B2AE3D27D4EB4FULL ^
                    (static_cast<std::uint64_t>(seed) << 32);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

// Water (shore signed distance > 0) at the nearest cell; false outside the grid.
bool WaterAt(const BevGrid& grid, const cv::Mat& shore, double e, double n, bool* inside) {
  const int c = static_cast<int>(std::floor((e - grid.origin_en.x()) / grid.cell_m));
  const int r = static_cast<int>(std::floor((n - grid.origin_en.y()) / grid.cell_m));
  *inside = c >= 0 && r >= 0 && c < grid.cols && r < grid.rows;
  return *inside && shore.ptr<std::uint8_t>(r)[c] > 128;
}

// The tree height at a point of the tree line, as a multiple of treeline_m: crowns on a 2.5 m
// grid (each its own height, pointed: lower away from the crown's centre) in stands that vary
// over ~40 m.
double CrownHeight(const Eigen::Vector2d& p) {
  constexpr double kCrown = 2.5;
  const double ce = std::floor(p.x() / kCrown), cn = std::floor(p.y() / kCrown);
  const double crown =
      0.8 + 0.4 * Hash01(static_cast<std::int64_t>(ce), static_cast<std::int64_t>(cn), 12);
  const Eigen::Vector2d centre((ce + 0.5) * kCrown, (cn + 0.5) * kCrown);
  const double shape = 1.0 - 0.3 * std::min(1.0, (p - centre).norm() / (0.6 * kCrown));
  const double stand = 0.88 + 0.15 * ValueNoise(p.x() / 40.0, p.y() / 40.0, 13);
  return std::clamp(stand * crown * shape, 0.4, 1.3);
}

void AddTrees(const BevGrid& grid, const cv::Mat& shore, Skyline* sky) {
  const double step = std::max(0.25, grid.cell_m);
  const Eigen::Vector2d c = sky->camera_enu.head<2>();
  for (int b = 0; b < kSkylineBins; ++b) {
    const Eigen::Vector2d dir = PseudoAzimuthDirection((b + 0.5) * (4.0 / kSkylineBins));
    // The ray's span over the grid rectangle (slabs); outside it everything is land.
    double t0 = 0.0, t1 = 1e9;
    for (int k = 0; k < 2; ++k) {
      const double lo = grid.origin_en[k], hi = lo + grid.cell_m * (k == 0 ? grid.cols : grid.rows);
      if (std::abs(dir[k]) < 1e-12) {
        if (c[k] < lo || c[k] > hi) t1 = -1.0;
        continue;
      }
      double a = (lo - c[k]) / dir[k], z = (hi - c[k]) / dir[k];
      if (a > z) std::swap(a, z);
      t0 = std::max(t0, a);
      t1 = std::min(t1, z);
    }
    double found = 42.0;  // no water on this bearing: trees just behind the camera's own shore
    if (t1 > t0) {
      bool seen_water = false, inside = true;
      double land_start = -1.0, setback = 12.0;
      found = std::max(t1, 30.0) + 12.0;
      for (double r = t0;; r += step) {
        const Eigen::Vector2d p = c + r * dir;
        const bool water = r < t1 && WaterAt(grid, shore, p.x(), p.y(), &inside);
        if (water) {
          seen_water = true;
          land_start = -1.0;
        } else if (seen_water && land_start < 0.0) {
          land_start = r;
          setback = 12.0 + 6.0 * ValueNoise(p.x() / 25.0, p.y() / 25.0, 11);
        }
        if (land_start >= 0.0 && (r - land_start >= setback || r >= t1)) {
          found = land_start + setback;
          break;
        }
        if (r >= t1) break;
      }
    }
    const Eigen::Vector2d t = c + found * dir;
    sky->tree_dist_m[b] = static_cast<float>(found);
    sky->tree_scale[b] = static_cast<float>(CrownHeight(t));
    sky->tree_tint[b] = static_cast<float>(
        std::clamp(0.35 + 1.2 * ValueNoise(t.x() / 45.0, t.y() / 45.0, 14), 0.0, 1.0));
  }
}

void AddBoxes(const std::vector<BoxObject>& boxes, double surface_up_m, Skyline* sky) {
  const Eigen::Vector3d& c = sky->camera_enu;
  const double h = c.z() - surface_up_m;  // the mirror camera is h below the plane
  for (const BoxObject& box : boxes) {
    float lo = 5.0f, hi = -1.0f;
    double nearest = 1e300;
    for (int k = 0; k < 4; ++k) {
      const double x = (k & 1 ? box.max.x() : box.min.x()) - c.x();
      const double y = (k & 2 ? box.max.y() : box.min.y()) - c.y();
      const float a = PseudoAzimuth(static_cast<float>(x), static_cast<float>(y));
      lo = std::min(lo, a);
      hi = std::max(hi, a);
      nearest = std::min(nearest, std::hypot(x, y));
    }
    const double top = box.max.z() - surface_up_m;
    if (nearest < 1.0 || top <= 0.0) continue;
    const double tan_mirror = (top + h) / nearest;
    const auto cover = [&](int b0, int b1) {
      for (int b = std::max(0, b0); b <= std::min(kSkylineBins - 1, b1); ++b) {
        const double old =
            sky->box_dist_m[b] < kNoObject ? (sky->box_top_m[b] + h) / sky->box_dist_m[b] : -1.0;
        if (tan_mirror <= old) continue;
        sky->box_dist_m[b] = static_cast<float>(nearest);
        sky->box_top_m[b] = static_cast<float>(top);
        sky->box_bgr[b] = {box.bgr.x(), box.bgr.y(), box.bgr.z()};
      }
    };
    constexpr float kPerUnit = kSkylineBins / 4.0f;
    if (hi - lo > 2.0f) {  // straddles north (pseudo-azimuth 0 = 4): two runs
      float wrap_lo = 5.0f, wrap_hi = -1.0f;
      for (int k = 0; k < 4; ++k) {
        const double x = (k & 1 ? box.max.x() : box.min.x()) - c.x();
        const double y = (k & 2 ? box.max.y() : box.min.y()) - c.y();
        const float a = PseudoAzimuth(static_cast<float>(x), static_cast<float>(y));
        if (a < 2.0f) wrap_hi = std::max(wrap_hi, a);
        if (a >= 2.0f) wrap_lo = std::min(wrap_lo, a);
      }
      cover(0, static_cast<int>(wrap_hi * kPerUnit));
      cover(static_cast<int>(wrap_lo * kPerUnit), kSkylineBins - 1);
    } else {
      cover(static_cast<int>(lo * kPerUnit), static_cast<int>(hi * kPerUnit));
    }
  }
}

}  // namespace

Eigen::Vector2d PseudoAzimuthDirection(double a) {
  // x >= 0: a = 1 - t; x < 0: a = 3 + t, with t = y / (|x| + |y|).
  double t, sign_x;
  if (a <= 2.0) {
    t = 1.0 - a;
    sign_x = 1.0;
  } else {
    t = a - 3.0;
    sign_x = -1.0;
  }
  const Eigen::Vector2d d(sign_x * (1.0 - std::abs(t)), t);
  return d.normalized();
}

double ValueNoise(double x, double y, unsigned seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double wx = x - fx, wy = y - fy;
  const double sx = wx * wx * (3.0 - 2.0 * wx), sy = wy * wy * (3.0 - 2.0 * wy);
  const double v00 = Hash01(ix, iy, seed), v10 = Hash01(ix + 1, iy, seed);
  const double v01 = Hash01(ix, iy + 1, seed), v11 = Hash01(ix + 1, iy + 1, seed);
  const double top = v00 + sx * (v10 - v00), bottom = v01 + sx * (v11 - v01);
  return 2.0 * (top + sy * (bottom - top)) - 1.0;
}

Skyline BuildSkyline(const BevGrid& grid, const cv::Mat& shore, const std::vector<BoxObject>& boxes,
                     double surface_up_m, const Eigen::Vector3d& camera_enu) {
  Skyline sky;
  sky.camera_enu = camera_enu;
  sky.tree_dist_m.assign(kSkylineBins, kNoObject);
  sky.tree_scale.assign(kSkylineBins, 1.0f);
  sky.tree_tint.assign(kSkylineBins, 0.0f);
  sky.box_dist_m.assign(kSkylineBins, kNoObject);
  sky.box_top_m.assign(kSkylineBins, 0.0f);
  sky.box_bgr.assign(kSkylineBins, {0.0f, 0.0f, 0.0f});
  AddTrees(grid, shore, &sky);
  AddBoxes(boxes, surface_up_m, &sky);
  return sky;
}

}  // namespace icewatch::sim
