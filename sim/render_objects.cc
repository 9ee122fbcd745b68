// Boxes and boards standing on the land: drawn over the ground pass, nearest last.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "sim/render_scene.h"
#include "sim/shading.h"

namespace icewatch::sim {

namespace {

// Pixel rectangle an object can cover: its undistorted bounding box's outline, distorted.
cv::Rect ObjectPixelBox(const CameraRays& rays, const std::vector<Eigen::Vector3d>& corners) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  int in_front = 0;
  for (const auto& p : corners) {
    const Eigen::Vector3d q = p - rays.centre_enu;
    const double z = q.dot(rays.forward);
    if (z <= 0.05) continue;
    ++in_front;
    const double x = q.dot(rays.right) / z;
    const double y = q.dot(rays.down) / z;
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  const cv::Rect full(0, 0, rays.width, rays.height);
  if (in_front == 0) return {};
  if (in_front < static_cast<int>(corners.size())) return full;  // straddles the camera plane
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  constexpr int kSteps = 24;
  for (int i = 0; i <= kSteps; ++i) {
    const double a = static_cast<double>(i) / kSteps;
    const double xs[4] = {x0 + a * (x1 - x0), x0 + a * (x1 - x0), x0, x1};
    const double ys[4] = {y0, y1, y0 + a * (y1 - y0), y0 + a * (y1 - y0)};
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d px = rays.Distort(xs[k], ys[k]);
      u0 = std::min(u0, px.x());
      u1 = std::max(u1, px.x());
      v0 = std::min(v0, px.y());
      v1 = std::max(v1, px.y());
    }
  }
  if (u1 < -2 || v1 < -2 || u0 > rays.width + 2 || v0 > rays.height + 2) return {};
  const int iu0 = static_cast<int>(std::floor(std::max(-10.0, u0))) - 2;
  const int iv0 = static_cast<int>(std::floor(std::max(-10.0, v0))) - 2;
  const int iu1 = static_cast<int>(std::ceil(std::min(rays.width + 10.0, u1))) + 2;
  const int iv1 = static_cast<int>(std::ceil(std::min(rays.height + 10.0, v1))) + 2;
  return cv::Rect(iu0, iv0, iu1 - iu0 + 1, iv1 - iv0 + 1) & full;
}

struct DrawItem {
  double distance;
  int box = -1;    // index into boxes, or
  int board = -1;  // index into boards
};

}  // namespace

void RenderObjects(const FrameContext& ctx, const CameraRays& rays, cv::Mat* image, cv::Mat* mask) {
  const StaticScene& sc = *ctx.scene;
  const Shading sh = MakeShading(ctx.appearance);
  std::vector<DrawItem> items;
  for (std::size_t i = 0; i < sc.boxes.size(); ++i) {
    const Eigen::Vector3d mid = 0.5 * (sc.boxes[i].min + sc.boxes[i].max);
    items.push_back({(mid - rays.centre_enu).norm(), static_cast<int>(i), -1});
  }
  for (std::size_t i = 0; i < sc.boards.size(); ++i) {
    items.push_back(
        {(sc.boards[i].centre - rays.centre_enu).norm() - 0.02, -1, static_cast<int>(i)});
  }
  std::sort(items.begin(), items.end(),
            [](const DrawItem& a, const DrawItem& b) { return a.distance > b.distance; });
  const Eigen::Vector3d& o = rays.centre_enu;
  for (const DrawItem& item : items) {
    if (item.box >= 0) {
      const BoxObject& b = sc.boxes[item.box];
      std::vector<Eigen::Vector3d> corners;
      corners.reserve(8);
      for (int k = 0; k < 8; ++k) {
        corners.emplace_back(k & 1 ? b.max.x() : b.min.x(), k & 2 ? b.max.y() : b.min.y(),
                             k & 4 ? b.max.z() : b.min.z());
      }
      const cv::Rect roi = ObjectPixelBox(rays, corners);
      for (int v = roi.y; v < roi.y + roi.height; ++v) {
        for (int u = roi.x; u < roi.x + roi.width; ++u) {
          double xu, yu;
          rays.Undistorted(u, v, &xu, &yu);
          const Eigen::Vector3d dir = rays.Ray(xu, yu);
          double t;
          Eigen::Vector3d normal;
          if (!IntersectBox(b, o, dir, &t, &normal)) continue;
          // Overcast: diffuse light from the whole sky, the same on every face.
          const float lambert =
              sh.overcast ? 0.35f : static_cast<float>(std::max(0.0, normal.dot(sh.sun)));
          const Bgr c{b.bgr.x(), b.bgr.y(), b.bgr.z()};
          Store(ApplyFog(sh, c * (sh.light * (0.55f + 0.6f * lambert)), t * dir.norm()),
                image->ptr<std::uint8_t>(v) + 3 * static_cast<std::ptrdiff_t>(u));
          if (mask) mask->ptr<std::uint8_t>(v)[u] = kMaskLand;
        }
      }
      continue;
    }
    const GcpBoard& bd = sc.boards[item.board];
    const cv::Mat& cells = sc.marker_cells[item.board];
    const double half = 0.5 * bd.panel_m;
    std::vector<Eigen::Vector3d> corners;
    corners.reserve(4);
    for (int k = 0; k < 4; ++k) {
      corners.push_back(bd.centre + half * ((k & 1) ? 1 : -1) * bd.right +
                        half * ((k & 2) ? 1 : -1) * bd.down);
    }
    const cv::Rect roi = ObjectPixelBox(rays, corners);
    // 4x4 supersampling: the marker edges are anti-aliased, which detectors expect.
    constexpr int kSs = 4;
    for (int v = roi.y; v < roi.y + roi.height; ++v) {
      for (int u = roi.x; u < roi.x + roi.width; ++u) {
        float sum = 0.0f;
        int hits = 0;
        double t_hit = 0.0;
        for (int sy = 0; sy < kSs; ++sy) {
          for (int sx = 0; sx < kSs; ++sx) {
            const double xdd = rays.xd[u] + ((sx + 0.5) / kSs - 0.5) / rays.k.f_px;
            const double ydd = rays.yd[v] + ((sy + 0.5) / kSs - 0.5) / rays.k.f_px;
            double xu, yu;
            rays.UndistortedAt(xdd, ydd, &xu, &yu);
            const Eigen::Vector3d dir = rays.Ray(xu, yu);
            const double denom = dir.dot(bd.normal);
            if (std::abs(denom) < 1e-12) continue;
            const double t = (bd.centre - o).dot(bd.normal) / denom;
            if (t <= 0.0) continue;
            const Eigen::Vector3d q = o + t * dir - bd.centre;
            const double a = q.dot(bd.right);
            const double b = q.dot(bd.down);
            if (std::abs(a) > half || std::abs(b) > half) continue;
            float value = 125.0f;  // back of the panel
            if (denom < 0.0) {
              value = 225.0f;
              const double hm = 0.5 * bd.marker_m;
              if (std::abs(a) < hm && std::abs(b) < hm) {
                const int col = std::clamp(static_cast<int>((a + hm) / bd.marker_m * cells.cols), 0,
                                           cells.cols - 1);
                const int row = std::clamp(static_cast<int>((b + hm) / bd.marker_m * cells.rows), 0,
                                           cells.rows - 1);
                value = cells.at<std::uint8_t>(row, col) ? 225.0f : 22.0f;
              }
            }
            sum += value;
            ++hits;
            t_hit = t * dir.norm();
          }
        }
        if (hits == 0) continue;
        std::uint8_t* px = image->ptr<std::uint8_t>(v) + 3 * static_cast<std::ptrdiff_t>(u);
        const float cover = static_cast<float>(hits) / (kSs * kSs);
        const float val = sum / hits;
        const Bgr panel = ApplyFog(sh, Bgr{val, val, val} * (0.85f + 0.15f * sh.light), t_hit);
        const Bgr behind{static_cast<float>(px[0]), static_cast<float>(px[1]),
                         static_cast<float>(px[2])};
        Store(Mix(behind, panel, cover), px);
        if (mask && cover >= 0.5f) mask->ptr<std::uint8_t>(v)[u] = kMaskLand;
      }
    }
  }
}

}  // namespace icewatch::sim
