#include "sim/bev_raster.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace icewatch::sim {
namespace {

constexpr int kShift = 4;  // fillPoly sub-cell precision bits

std::vector<cv::Point> ToCells(const BevGrid& grid, const Ring& ring) {
  std::vector<cv::Point> pts;
  pts.reserve(ring.size());
  constexpr double kScale = 1 << kShift;
  for (const auto& p : ring) {
    // Cell (c, r) has its centre at integer c, r in fillPoly coordinates.
    const double c = (p.x() - grid.origin_en.x()) / grid.cell_m - 0.5;
    const double r = (p.y() - grid.origin_en.y()) / grid.cell_m - 0.5;
    pts.emplace_back(static_cast<int>(std::lround(c * kScale)),
                     static_cast<int>(std::lround(r * kScale)));
  }
  return pts;
}

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// inside: 255 inside, 0 outside -> encoded signed distance. Cells within a few cells of an edge
// get the exact distance to the edges (and an exact inside test): the zero crossing of the
// bilinear sample then follows the true polygon, not the cell staircase.
template <typename InsideFn>
cv::Mat Encode(const BevGrid& grid, const cv::Mat& inside, const std::vector<const Ring*>& edges,
               InsideFn&& inside_exact) {
  cv::Mat dist_in, dist_out;
  cv::distanceTransform(inside, dist_in, cv::DIST_L2, cv::DIST_MASK_5);
  cv::Mat outside;
  cv::bitwise_not(inside, outside);
  cv::distanceTransform(outside, dist_out, cv::DIST_L2, cv::DIST_MASK_5);

  constexpr int kBand = 3;  // cells
  cv::Mat exact(inside.size(), CV_32F, cv::Scalar(1e9f));
  for (const Ring* ring : edges) {
    for (std::size_t i = 0; i < ring->size(); ++i) {
      const Eigen::Vector2d& a = (*ring)[i];
      const Eigen::Vector2d& b = (*ring)[(i + 1) % ring->size()];
      const auto cell = [&](double v, double o) {
        return static_cast<int>(std::floor((v - o) / grid.cell_m));
      };
      const int c0 = std::max(0, cell(std::min(a.x(), b.x()), grid.origin_en.x()) - kBand);
      const int c1 = std::min(grid.cols - 1, cell(std::max(a.x(), b.x()), grid.origin_en.x()) + kBand);
      const int r0 = std::max(0, cell(std::min(a.y(), b.y()), grid.origin_en.y()) - kBand);
      const int r1 = std::min(grid.rows - 1, cell(std::max(a.y(), b.y()), grid.origin_en.y()) + kBand);
      for (int r = r0; r <= r1; ++r) {
        float* ex = exact.ptr<float>(r);
        for (int c = c0; c <= c1; ++c) {
          const Eigen::Vector2d p = grid.origin_en + grid.cell_m * Eigen::Vector2d(c + 0.5, r + 0.5);
          const double d = SegmentDistance(p, a, b);
          if (d < ex[c]) ex[c] = static_cast<float>(d);
        }
      }
    }
  }

  cv::Mat out(inside.size(), CV_8U);
  const double half = 0.5 * grid.cell_m;
  const double band_m = kBand * grid.cell_m;
  for (int r = 0; r < inside.rows; ++r) {
    const std::uint8_t* in = inside.ptr<std::uint8_t>(r);
    const float* di = dist_in.ptr<float>(r);
    const float* dout = dist_out.ptr<float>(r);
    const float* ex = exact.ptr<float>(r);
    std::uint8_t* o = out.ptr<std::uint8_t>(r);
    for (int c = 0; c < inside.cols; ++c) {
      double sd;
      if (ex[c] < band_m) {
        const Eigen::Vector2d p = grid.origin_en + grid.cell_m * Eigen::Vector2d(c + 0.5, r + 0.5);
        sd = inside_exact(p) ? ex[c] : -ex[c];
      } else {
        // distanceTransform: centre-to-centre distance to the other class; the edge lies about
        // half a cell before it.
        sd = in[c] ? (di[c] * grid.cell_m - half) : -(dout[c] * grid.cell_m - half);
      }
      const double v = std::clamp(128.0 + std::round(sd * kBevUnitsPerM), 1.0, 255.0);
      o[c] = static_cast<std::uint8_t>(v);
    }
  }
  return out;
}

}  // namespace

BevGrid MakeBevGrid(const Ring& reservoir, double cell_m, double margin_m) {
  Eigen::Vector2d lo = reservoir.front(), hi = reservoir.front();
  for (const auto& p : reservoir) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  BevGrid g;
  g.cell_m = cell_m;
  g.origin_en = lo - Eigen::Vector2d::Constant(margin_m);
  g.cols = static_cast<int>(std::ceil((hi.x() - lo.x() + 2 * margin_m) / cell_m));
  g.rows = static_cast<int>(std::ceil((hi.y() - lo.y() + 2 * margin_m) / cell_m));
  return g;
}

cv::Mat BuildShoreRaster(const BevGrid& grid, const Ring& reservoir) {
  cv::Mat inside(grid.rows, grid.cols, CV_8U, cv::Scalar(0));
  const std::vector<std::vector<cv::Point>> polys{ToCells(grid, reservoir)};
  cv::fillPoly(inside, polys, cv::Scalar(255), cv::LINE_8, kShift);
  return Encode(grid, inside, {&reservoir},
                [&](const Eigen::Vector2d& p) { return PointInRing(reservoir, p); });
}

cv::Mat BuildIceRaster(const BevGrid& grid, const Ring& reservoir,
                       const std::vector<Polygon>& polygons) {
  if (polygons.empty()) return {};
  cv::Mat ice(grid.rows, grid.cols, CV_8U, cv::Scalar(0));
  for (const auto& polygon : polygons) {
    if (polygon.empty()) continue;
    // Each polygon on its own (exterior minus its holes), then OR: nested polygons stay right.
    const auto exterior = ToCells(grid, polygon.front());
    const cv::Rect box = cv::boundingRect(exterior) & cv::Rect(0, 0, grid.cols << kShift, grid.rows << kShift);
    cv::Rect roi(box.x >> kShift, box.y >> kShift, (box.width >> kShift) + 3,
                 (box.height >> kShift) + 3);
    roi &= cv::Rect(0, 0, grid.cols, grid.rows);
    if (roi.empty()) continue;
    cv::Mat local(roi.size(), CV_8U, cv::Scalar(0));
    const cv::Point offset(-roi.x << kShift, -roi.y << kShift);
    cv::fillPoly(local, std::vector<std::vector<cv::Point>>{exterior}, cv::Scalar(255), cv::LINE_8,
                 kShift, offset);
    for (std::size_t h = 1; h < polygon.size(); ++h) {
      cv::fillPoly(local, std::vector<std::vector<cv::Point>>{ToCells(grid, polygon[h])},
                   cv::Scalar(0), cv::LINE_8, kShift, offset);
    }
    cv::Mat dst = ice(roi);
    cv::bitwise_or(dst, local, dst);
  }
  cv::Mat res(grid.rows, grid.cols, CV_8U, cv::Scalar(0));
  cv::fillPoly(res, std::vector<std::vector<cv::Point>>{ToCells(grid, reservoir)}, cv::Scalar(255),
               cv::LINE_8, kShift);
  cv::bitwise_and(ice, res, ice);
  std::vector<const Ring*> edges{&reservoir};
  for (const auto& polygon : polygons) {
    for (const auto& ring : polygon) edges.push_back(&ring);
  }
  return Encode(grid, ice, edges, [&](const Eigen::Vector2d& p) {
    return PointInRing(reservoir, p) && PointInIce(polygons, p);
  });
}

cv::Mat BuildSceneRaster(const cv::Mat& shore, const cv::Mat& ice) {
  cv::Mat ice_channel = ice.empty() ? cv::Mat(shore.size(), CV_8U, cv::Scalar(1)) : ice;
  cv::Mat out;
  cv::merge(std::vector<cv::Mat>{shore, ice_channel}, out);
  return out;
}

bool PointInRing(const Ring& ring, const Eigen::Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const auto& a = ring[i];
    const auto& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

bool PointInIce(const std::vector<Polygon>& polygons, const Eigen::Vector2d& p) {
  for (const auto& polygon : polygons) {
    if (polygon.empty() || !PointInRing(polygon.front(), p)) continue;
    bool in_hole = false;
    for (std::size_t h = 1; h < polygon.size(); ++h) in_hole = in_hole || PointInRing(polygon[h], p);
    if (!in_hole) return true;
  }
  return false;
}

}  // namespace icewatch::sim
