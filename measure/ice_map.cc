#include "measure/ice_map.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "measure/scratch.h"
#include "measure/stereo.h"

namespace icewatch::measure {

void IceMapOptions::Check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("IceMapOptions.") + name + ": must be > 0, got " +
                                  std::to_string(v));
    }
  };
  positive(cell_m, "cell_m");
  positive(mask_sigma_px, "mask_sigma_px");
  if (!(vote_resolution_px >= 0.0) || !std::isfinite(vote_resolution_px)) {
    throw std::invalid_argument("IceMapOptions.vote_resolution_px: must be >= 0, got " +
                                std::to_string(vote_resolution_px));
  }
  positive(max_range_m, "max_range_m");
  if (!(single_class_vote_weight > 0.0 && single_class_vote_weight <= 1.0)) {
    throw std::invalid_argument("IceMapOptions.single_class_vote_weight: must be in (0, 1], got " +
                                std::to_string(single_class_vote_weight));
  }
  if (shore_fill_cells < 1 || shore_fill_cells > 8) {
    throw std::invalid_argument("IceMapOptions.shore_fill_cells: must be in 1..8, got " +
                                std::to_string(shore_fill_cells));
  }
  if (!(area_ramp > 0.0 && area_ramp <= 1.0)) {
    throw std::invalid_argument("IceMapOptions.area_ramp: must be in (0, 1], got " +
                                std::to_string(area_ramp));
  }
  if (area_ramp_cells < -1 || area_ramp_cells > 64) {
    throw std::invalid_argument("IceMapOptions.area_ramp_cells: must be in -1..64, got " +
                                std::to_string(area_ramp_cells));
  }
  if (shoreline_supersample < 1 || shoreline_supersample > 16) {
    throw std::invalid_argument("IceMapOptions.shoreline_supersample: must be in 1..16, got " +
                                std::to_string(shoreline_supersample));
  }
  if (!(min_valid > 0.0 && min_valid <= 1.0)) {
    throw std::invalid_argument("IceMapOptions.min_valid: must be in (0, 1], got " +
                                std::to_string(min_valid));
  }
  if (!(simplify_m >= 0.0)) throw std::invalid_argument("IceMapOptions.simplify_m: must be >= 0");
  if (!(min_polygon_area_m2 >= 0.0)) {
    throw std::invalid_argument("IceMapOptions.min_polygon_area_m2: must be >= 0");
  }
}

RunLengthMask::RunLengthMask(const cv::Mat1b& mask) {
  if (mask.cols > 65535) {
    throw std::invalid_argument("RunLengthMask: mask of " + std::to_string(mask.cols) +
                                " columns is wider than 65535");
  }
  rows_ = mask.rows;
  cols_ = mask.cols;
  row_begin_.reserve(static_cast<std::size_t>(rows_) + 1);
  for (int r = 0; r < rows_; ++r) {
    row_begin_.push_back(static_cast<std::uint32_t>(run_end_.size()));
    const unsigned char* p = mask.ptr(r);
    for (int c = 0; c < cols_;) {
      const unsigned char v = p[c];
      int e = c + 1;
      while (e < cols_ && p[e] == v) ++e;
      run_end_.push_back(static_cast<std::uint16_t>(e));
      run_value_.push_back(v);
      c = e;
    }
  }
  row_begin_.push_back(static_cast<std::uint32_t>(run_end_.size()));
  run_end_.shrink_to_fit();
  run_value_.shrink_to_fit();
}

unsigned char RunLengthMask::At(int row, int col) const {
  const auto b = run_end_.begin() + row_begin_[static_cast<std::size_t>(row)];
  const auto e = run_end_.begin() + row_begin_[static_cast<std::size_t>(row) + 1];
  const auto it = std::upper_bound(b, e, static_cast<std::uint16_t>(col));
  return run_value_[static_cast<std::size_t>(it - run_end_.begin())];
}

cv::Mat1b RunLengthMask::Decode() const {
  cv::Mat1b out(rows_, cols_);
  for (int r = 0; r < rows_; ++r) {
    unsigned char* p = out.ptr(r);
    int c = 0;
    for (std::uint32_t i = row_begin_[r]; i < row_begin_[r + 1]; ++i) {
      std::memset(p + c, run_value_[i], static_cast<std::size_t>(run_end_[i] - c));
      c = run_end_[i];
    }
  }
  return out;
}

std::size_t RunLengthMask::bytes() const {
  return row_begin_.capacity() * sizeof(std::uint32_t) +
         run_end_.capacity() * sizeof(std::uint16_t) + run_value_.capacity();
}

Eigen::Vector2d IceMap::CellCentre(int row, int col) const {
  return {raster_origin_en.x() + (col + 0.5) * cell_m, raster_origin_en.y() - (row + 0.5) * cell_m};
}

double EdgeAreaSigma(const std::vector<TriangulatedEdge>& edges) {
  double sum = 0.0;
  for (const auto& edge : edges) {
    for (const auto& line : edge.polylines) {
      const size_t n = line.size();
      if (n < 2) continue;
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d prev = line[i == 0 ? 0 : i - 1].point_en;
        const Eigen::Vector2d next = line[i + 1 == n ? n - 1 : i + 1].point_en;
        const Eigen::Vector2d t = next - prev;
        const double len = 0.5 * t.norm();
        if (len <= 0.0) continue;
        const Eigen::Vector2d normal(-t.y() / t.norm(), t.x() / t.norm());
        const double s2 = normal.dot(line[i].covariance * normal);
        sum += std::max(s2, 0.0) * len * len;
      }
    }
  }
  return std::sqrt(sum);
}

namespace {

struct SoftMask {
  cv::Mat1f ice;    // smoothed ice share among valid pixels
  cv::Mat1f valid;  // smoothed validity
};

SoftMask MakeSoftMask(const cv::Mat1b& mask, double sigma) {
  SoftMask s;
  s.ice = internal::ScratchMat(internal::kScratchFrameA, mask.rows, mask.cols, CV_32F);
  s.valid = internal::ScratchMat(internal::kScratchFrameB, mask.rows, mask.cols, CV_32F);
  for (int r = 0; r < mask.rows; ++r) {
    const unsigned char* m = mask.ptr(r);
    float* pi = s.ice.ptr<float>(r);
    float* pv = s.valid.ptr<float>(r);
    for (int c = 0; c < mask.cols; ++c) {
      pi[c] = m[c] == 2 ? 1.0f : 0.0f;
      pv[c] = (m[c] == 1 || m[c] == 2) ? 1.0f : 0.0f;
    }
  }
  // In place: two full-frame buffers instead of four (large allocations cost page faults).
  cv::GaussianBlur(s.ice, s.ice, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
  cv::GaussianBlur(s.valid, s.valid, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
  for (int r = 0; r < mask.rows; ++r) {
    float* pi = s.ice.ptr<float>(r);
    const float* pv = s.valid.ptr<float>(r);
    // The division runs unconditionally (by a safe divisor, same quotient where used) so that
    // the loop vectorises without -fno-trapping-math.
    for (int c = 0; c < mask.cols; ++c) {
      const float q = pi[c] / std::max(pv[c], 1e-3f);
      pi[c] = pv[c] > 1e-3f ? q : 0.0f;
    }
  }
  return s;
}

// Bilinear taps at (x, y), shared by the same-sized soft ice and validity rasters.
struct BilinearTap {
  int o00, o01, o10, o11;  // element offsets of the four neighbours
  double fx, fy;
  float At(const cv::Mat1f& m) const {
    const float* p = m.ptr<float>();
    return static_cast<float>((1 - fy) * ((1 - fx) * p[o00] + fx * p[o01]) +
                              fy * ((1 - fx) * p[o10] + fx * p[o11]));
  }
};

// (x, y) inside [0, cols-1] x [0, rows-1] (the caller checks): truncation is the floor and the
// weights are in [0, 1).
BilinearTap TapAt(const cv::Mat1f& m, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const int step = static_cast<int>(m.step1());
  return {y0 * step + x0, y0 * step + x1, y1 * step + x0, y1 * step + x1, x - x0, y - y0};
}

// Narrows [lo, hi] to the cols where a + b col >= 0 (empty: lo > hi).
void ClipLinear(double a, double b, double* lo, double* hi) {
  if (b == 0.0) {
    if (a < 0.0) *lo = *hi + 1.0;
    return;
  }
  const double x = -a / b;
  if (b > 0.0) {
    *lo = std::max(*lo, x);
  } else {
    *hi = std::min(*hi, x);
  }
}

void CheckRing(const Ring2& reservoir) {
  if (reservoir.size() < 3) {
    throw std::invalid_argument("BuildIceMap: reservoir shoreline needs >= 3 vertices, got " +
                                std::to_string(reservoir.size()));
  }
  for (size_t i = 0; i < reservoir.size(); ++i) {
    if (!reservoir[i].allFinite()) {
      throw std::invalid_argument("BuildIceMap: reservoir vertex " + std::to_string(i) +
                                  " is not finite");
    }
  }
  if (std::abs(SignedRingArea(reservoir)) <= 0.0) {
    throw std::invalid_argument("BuildIceMap: reservoir shoreline has zero area");
  }
}

// Even-odd point-in-polygon test.
bool InRing(const Ring2& ring, const Eigen::Vector2d& p) {
  bool in = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Eigen::Vector2d& a = ring[i];
    const Eigen::Vector2d& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

Ring2 ContourToRing(const std::vector<cv::Point>& contour, const IceMap& map) {
  Ring2 ring;
  ring.reserve(contour.size());
  for (const auto& p : contour) ring.push_back(map.CellCentre(p.y, p.x));
  return ring;
}

Ring2 Orient(Ring2 ring, bool ccw) {
  if ((SignedRingArea(ring) > 0) != ccw) std::reverse(ring.begin(), ring.end());
  return ring;
}

}  // namespace

IceMap BuildIceMap(const Ring2& reservoir, double surface_up_m,
                   const std::vector<IceObservation>& observations,
                   const std::vector<TriangulatedEdge>& edges, const IceMapOptions& options) {
  options.Check();
  CheckRing(reservoir);
  IceMap map;
  map.cell_m = options.cell_m;
  map.reservoir_area_m2 = std::abs(SignedRingArea(reservoir));
  Eigen::Vector2d lo = reservoir[0], hi = reservoir[0];
  for (const auto& v : reservoir) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double cell = options.cell_m;
  // Two cells of margin on each side: shoreline cells always have neighbours.
  const int cols = static_cast<int>(std::ceil((hi.x() - lo.x()) / cell)) + 4;
  const int rows = static_cast<int>(std::ceil((hi.y() - lo.y()) / cell)) + 4;
  if (static_cast<double>(cols) * rows > 6e7) {
    throw std::invalid_argument("BuildIceMap: raster of " + std::to_string(cols) + "x" +
                                std::to_string(rows) + " cells is too large; raise cell_m");
  }
  map.raster_origin_en = {lo.x() - 2 * cell, hi.y() + 2 * cell};

  // Share of each cell inside the shoreline: a fill at cell resolution, then supersampled
  // point-in-polygon tests only in the band of cells along the shoreline.
  using internal::ScratchMat;
  cv::Mat1f inside = ScratchMat(internal::kScratchRaster0, rows, cols, CV_32F);
  inside.setTo(0.0f);
  {
    cv::Mat1b coarse = ScratchMat(internal::kScratchRaster1, rows, cols, CV_8U);
    coarse.setTo(0);
    constexpr int kShift = 8;
    std::vector<cv::Point> pts;
    for (const auto& v : reservoir) {
      const double x = (v.x() - map.raster_origin_en.x()) / cell - 0.5;
      const double y = (map.raster_origin_en.y() - v.y()) / cell - 0.5;
      pts.emplace_back(static_cast<int>(std::lround(x * (1 << kShift))),
                       static_cast<int>(std::lround(y * (1 << kShift))));
    }
    cv::fillPoly(coarse, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(1), cv::LINE_8,
                 kShift);
    cv::Mat1b grown = ScratchMat(internal::kScratchRaster2, rows, cols, CV_8U);
    cv::Mat1b shrunk = ScratchMat(internal::kScratchRaster3, rows, cols, CV_8U);
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5));
    cv::dilate(coarse, grown, kernel);
    cv::erode(coarse, shrunk, kernel);
    const int ss = options.shoreline_supersample;
    for (int r = 0; r < rows; ++r) {
      for (int col = 0; col < cols; ++col) {
        if (shrunk(r, col)) {
          inside(r, col) = 1.0f;
        } else if (grown(r, col)) {
          int in = 0;
          for (int i = 0; i < ss; ++i) {
            for (int j = 0; j < ss; ++j) {
              const Eigen::Vector2d q(map.raster_origin_en.x() + (col + (j + 0.5) / ss) * cell,
                                      map.raster_origin_en.y() - (r + (i + 0.5) / ss) * cell);
              in += InRing(reservoir, q);
            }
          }
          inside(r, col) = static_cast<float>(in) / static_cast<float>(ss * ss);
        }
      }
    }
  }

  cv::Mat1f sum_w = ScratchMat(internal::kScratchRaster4, rows, cols, CV_32F);
  cv::Mat1f sum_ice = ScratchMat(internal::kScratchRaster5, rows, cols, CV_32F);
  sum_w.setTo(0.0f);
  sum_ice.setTo(0.0f);
  for (size_t k = 0; k < observations.size(); ++k) {
    const IceObservation& obs = observations[k];
    const Intrinsics& in = obs.view.intrinsics;
    if (!obs.HasMask()) continue;
    if (obs.MaskCols() != in.width || obs.MaskRows() != in.height) {
      throw std::invalid_argument("BuildIceMap: observation " + std::to_string(k) + " mask is " +
                                  std::to_string(obs.MaskCols()) + "x" +
                                  std::to_string(obs.MaskRows()) + ", its image is " +
                                  std::to_string(in.width) + "x" + std::to_string(in.height));
    }
    obs.error.Check();
    const double height = obs.view.center_in_enu.z() - surface_up_m;
    if (!(height > 0.0)) continue;
    // A packed mask is decoded for this view only (one frame's worth at a time).
    const SoftMask soft = MakeSoftMask(obs.mask.empty() ? obs.packed_mask->Decode() : obs.mask,
                                       options.mask_sigma_px);
    ViewAngles angles = obs.view.angles;
    angles.depression_rad += obs.depression_correction_rad;
    const Eigen::Matrix3d cam_from_enu = EnuFromCam(angles).transpose();
    const Eigen::Vector3d c = obs.view.center_in_enu;
    // Loose field-of-view bound on undistorted coordinates before the exact projection.
    const double xmax = 1.3 * std::max(in.cx + 1, in.width - in.cx) / in.fx;
    const double ymax = 1.3 * std::max(in.cy + 1, in.height - in.cy) / in.fy;
    const double sd = DegToRad(obs.error.depression_deg);
    const double vote_row_px = std::hypot(obs.error.row_px, options.vote_resolution_px);
    const double vote_scale = obs.single_class ? options.single_class_vote_weight : 1.0;
    // Only cells inside the view's ground footprint (bounding box of the image border's ground
    // points, rays above the horizon cut at max_range_m) need the exact projection.
    int r_lo = rows, r_hi = -1, c_lo = cols, c_hi = -1;
    double reach = 0.0;  // farthest shoreline vertex: no cell lies beyond it
    for (const auto& v : reservoir) reach = std::max(reach, (v - c.head<2>()).norm());
    reach = std::min(reach + 2 * cell, options.max_range_m);
    {
      const CameraView corrected{obs.view.center_in_enu, angles, in};
      auto extend = [&](const Eigen::Vector2d& g) {
        const int cc = static_cast<int>(std::floor((g.x() - map.raster_origin_en.x()) / cell));
        const int rr = static_cast<int>(std::floor((map.raster_origin_en.y() - g.y()) / cell));
        c_lo = std::min(c_lo, cc);
        c_hi = std::max(c_hi, cc);
        r_lo = std::min(r_lo, rr);
        r_hi = std::max(r_hi, rr);
      };
      extend(c.head<2>());
      constexpr int kSamples = 32;
      for (int i = 0; i <= kSamples; ++i) {
        const double f = static_cast<double>(i) / kSamples;
        for (const Eigen::Vector2d& px : {Eigen::Vector2d(f * (in.width - 1), 0.0),
                                          Eigen::Vector2d(f * (in.width - 1), in.height - 1.0),
                                          Eigen::Vector2d(0.0, f * (in.height - 1)),
                                          Eigen::Vector2d(in.width - 1.0, f * (in.height - 1))}) {
          const Eigen::Vector3d ray = EnuRayFromPixel(corrected, px);
          const GroundHit hit = IntersectSurface(c, ray, surface_up_m);
          const Eigen::Vector2d h = ray.head<2>().norm() > 1e-12
                                        ? Eigen::Vector2d(ray.head<2>().normalized())
                                        : Eigen::Vector2d::Zero();
          if (hit.ok() &&
              (hit.point_in_enu.head<2>() - c.head<2>()).norm() <= options.max_range_m) {
            extend(hit.point_in_enu.head<2>());
          } else {
            extend(c.head<2>() + options.max_range_m * h);
          }
        }
      }
      r_lo = std::max(r_lo - 2, 0);
      c_lo = std::max(c_lo - 2, 0);
      r_hi = std::min(r_hi + 2, rows - 1);
      c_hi = std::min(c_hi + 2, cols - 1);
    }
    // Per row, the camera-frame point of a cell centre is linear in col: the field-of-view
    // bound and the reach bound cut the row to a column interval (widened by 2 cells against
    // rounding); the exact per-cell tests below still decide, so the result is unchanged.
    const Eigen::Vector3d step_cam = cam_from_enu.col(0) * cell;
    const double ex = map.raster_origin_en.x() + 0.5 * cell - c.x();
    // Rows are independent (each cell is written by its own row only, in observation order),
    // so they run in parallel with the same sums; the merge is the patrol's tail.
    const auto project_rows = [&](const cv::Range& band) {
      for (int r = band.start; r < band.end; ++r) {
        const double ey = map.raster_origin_en.y() - (r + 0.5) * cell - c.y();
        if (ey * ey > reach * reach) continue;
        const Eigen::Vector3d base_cam =
            cam_from_enu * Eigen::Vector3d(ex, ey, surface_up_m - c.z());
        double lo = c_lo, hi = c_hi;
        const double half = std::sqrt(reach * reach - ey * ey);
        lo = std::max(lo, (-half - ex) / cell - 0.5);
        hi = std::min(hi, (half - ex) / cell + 0.5);
        ClipLinear(base_cam.z(), step_cam.z(), &lo, &hi);
        ClipLinear(xmax * base_cam.z() - base_cam.x(), xmax * step_cam.z() - step_cam.x(), &lo,
                   &hi);
        ClipLinear(xmax * base_cam.z() + base_cam.x(), xmax * step_cam.z() + step_cam.x(), &lo,
                   &hi);
        ClipLinear(ymax * base_cam.z() - base_cam.y(), ymax * step_cam.z() - step_cam.y(), &lo,
                   &hi);
        ClipLinear(ymax * base_cam.z() + base_cam.y(), ymax * step_cam.z() + step_cam.y(), &lo,
                   &hi);
        if (!(lo <= hi)) continue;
        const int col_lo =
            static_cast<int>(std::max(std::floor(lo) - 2.0, static_cast<double>(c_lo)));
        const int col_hi =
            static_cast<int>(std::min(std::ceil(hi) + 2.0, static_cast<double>(c_hi)));
        const float* pin = inside.ptr<float>(r);
        float* pw = sum_w.ptr<float>(r);
        float* pi = sum_ice.ptr<float>(r);
        for (int col = col_lo; col <= col_hi; ++col) {
          if (pin[col] <= 0.0f) continue;
          const Eigen::Vector2d g = map.CellCentre(r, col);
          const Eigen::Vector3d d(g.x() - c.x(), g.y() - c.y(), surface_up_m - c.z());
          const double range = d.head<2>().norm();
          if (range > reach) continue;
          const Eigen::Vector3d pc = cam_from_enu * d;
          if (pc.z() <= 0.0) continue;
          const double x = pc.x() / pc.z(), y = pc.y() / pc.z();
          if (std::abs(x) > xmax || std::abs(y) > ymax) continue;
          const Eigen::Vector2d dist = Distort(in, {x, y});
          const double u = in.fx * dist.x() + in.cx, v = in.fy * dist.y() + in.cy;
          if (u < 0.0 || v < 0.0 || u > in.width - 1.0 || v > in.height - 1.0) continue;
          const BilinearTap tap = TapAt(soft.valid, u, v);
          if (tap.At(soft.valid) < options.min_valid) continue;
          const double s_rad =
              RadialPrecision(range, height, sd, in.fy, vote_row_px, obs.error.height_m);
          const double w = vote_scale / std::max(s_rad * s_rad, 1e-6);
          pw[col] += static_cast<float>(w);
          pi[col] += static_cast<float>(w * tap.At(soft.ice));
        }
      }
    };
    if (r_lo <= r_hi) cv::parallel_for_(cv::Range(r_lo, r_hi + 1), project_rows);
  }

  // Shoreline cells whose centre lies on land get no vote (the masks exclude land, and the ROI
  // stops a pixel or so inside the shoreline): unobserved cells within shore_fill_cells of the
  // outside take the fused value of their observed neighbours, ring by ring from the outside
  // in, so full cover reaches the shoreline.
  struct Fill {
    int r, col;
    float w, wi;
  };
  std::vector<Fill> fills;
  for (int ring = 1; ring <= options.shore_fill_cells; ++ring) {
    // Updates are applied after the scan so that every cell reads unfilled neighbours.
    fills.clear();
    for (int r = 1; r + 1 < rows; ++r) {
      const float* pin = inside.ptr<float>(r);
      const float* pw = sum_w.ptr<float>(r);
      for (int col = 1; col + 1 < cols; ++col) {
        if (!(pin[col] > 0.0f) || pw[col] > 0.0f) continue;
        float min_inside = 1.0f;
        for (int dr = std::max(-ring, -r); dr <= std::min(ring, rows - 1 - r); ++dr) {
          const float* q = inside.ptr<float>(r + dr);
          for (int dc = std::max(-ring, -col); dc <= std::min(ring, cols - 1 - col); ++dc) {
            min_inside = std::min(min_inside, q[col + dc]);
          }
        }
        if (min_inside > 0.0f) continue;  // farther from the shoreline
        float w = 0.0f, wi = 0.0f;
        for (int dr = -1; dr <= 1; ++dr) {
          for (int dc = -1; dc <= 1; ++dc) {
            w += sum_w(r + dr, col + dc);
            wi += sum_ice(r + dr, col + dc);
          }
        }
        if (w > 0.0f) fills.push_back({r, col, w, wi});
      }
    }
    for (const Fill& f : fills) {
      sum_w(f.r, f.col) = f.w;
      sum_ice(f.r, f.col) = f.wi;
    }
  }

  map.raster = cv::Mat1b(rows, cols, static_cast<unsigned char>(kCellOutside));
  map.ice_probability = cv::Mat1f(rows, cols, 0.0f);
  const double cell_area = cell * cell;
  double inside_area = 0.0, observed = 0.0, ice = 0.0;
  for (int r = 0; r < rows; ++r) {
    for (int col = 0; col < cols; ++col) {
      if (inside(r, col) <= 0.0f) continue;
      if (sum_w(r, col) <= 0.0f) {
        map.raster(r, col) = kCellUnobserved;
        continue;
      }
      const double p = std::clamp(sum_ice(r, col) / sum_w(r, col), 0.0f, 1.0f);
      map.ice_probability(r, col) = static_cast<float>(p);
      map.raster(r, col) = p >= 0.5 ? kCellIce : kCellWater;
    }
  }
  // The cells across the map's ice/water boundary (within area_ramp_cells of both classes):
  // only there is a fused share between the classes an edge's sub-cell position.
  cv::Mat1b across_edge;
  if (options.area_ramp_cells >= 0) {
    const cv::Mat kernel = cv::getStructuringElement(
        cv::MORPH_RECT, cv::Size(2 * options.area_ramp_cells + 1, 2 * options.area_ramp_cells + 1));
    cv::Mat1b near_ice, near_water;
    cv::dilate(map.raster == kCellIce, near_ice, kernel);
    cv::dilate(map.raster == kCellWater, near_water, kernel);
    across_edge = near_ice & near_water;
  }
  for (int r = 0; r < rows; ++r) {
    for (int col = 0; col < cols; ++col) {
      const double f = inside(r, col);
      if (f <= 0.0) continue;
      inside_area += f * cell_area;
      const unsigned char code = map.raster(r, col);
      if (code != kCellIce && code != kCellWater) continue;
      observed += f * cell_area;
      const double p = map.ice_probability(r, col);
      const bool ramp = across_edge.empty() || across_edge(r, col) != 0;
      const double share = ramp ? std::clamp((p - 0.5) / options.area_ramp + 0.5, 0.0, 1.0)
                                : (code == kCellIce ? 1.0 : 0.0);
      ice += f * share * cell_area;
    }
  }
  // The supersampled fill and the shoelace differ by the fill's edge rule; scale to the
  // surveyed area so full cover gives exactly the reservoir.
  const double scale = inside_area > 0.0 ? map.reservoir_area_m2 / inside_area : 1.0;
  map.observed_area_m2 = observed * scale;
  map.ice_area_m2 = ice * scale;
  map.coverage = map.reservoir_area_m2 > 0 ? map.observed_area_m2 / map.reservoir_area_m2 : 0.0;
  map.ice_fraction = map.observed_area_m2 > 0 ? map.ice_area_m2 / map.observed_area_m2 : 0.0;
  map.area_sigma_m2 = EdgeAreaSigma(edges);

  // Vectorise: outer contours are ice polygons, their children holes (open leads).
  cv::Mat1b ice_mask = map.raster == kCellIce;
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(ice_mask, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  const double eps_cells = options.simplify_m / cell;
  auto simplified = [&](const std::vector<cv::Point>& c) {
    if (eps_cells <= 0.0) return c;
    std::vector<cv::Point> out;
    cv::approxPolyDP(c, out, eps_cells, true);
    return out;
  };
  for (size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][3] >= 0) continue;  // a hole: handled with its parent
    Ring2 outer = ContourToRing(simplified(contours[i]), map);
    if (outer.size() < 3 || std::abs(SignedRingArea(outer)) < options.min_polygon_area_m2) {
      continue;
    }
    Polygon2 polygon = {Orient(std::move(outer), true)};
    for (int h = hierarchy[i][2]; h >= 0; h = hierarchy[h][0]) {
      Ring2 hole = ContourToRing(simplified(contours[h]), map);
      if (hole.size() < 3 || std::abs(SignedRingArea(hole)) < options.min_polygon_area_m2) {
        continue;
      }
      polygon.push_back(Orient(std::move(hole), false));
    }
    map.ice_polygons.push_back(std::move(polygon));
  }
  return map;
}

nlohmann::json IceMapGeoJson(const IceMap& map, const EnuFrame& frame, double surface_up_m) {
  const nlohmann::json props = {{"ice_area_m2", map.ice_area_m2},
                                {"area_sigma_m2", map.area_sigma_m2},
                                {"ice_fraction", map.ice_fraction},
                                {"coverage", map.coverage},
                                {"reservoir_area_m2", map.reservoir_area_m2},
                                {"observed_area_m2", map.observed_area_m2},
                                {"cell_m", map.cell_m}};
  return GeoJsonFeatureCollection(map.ice_polygons, frame, surface_up_m, props);
}

}  // namespace icewatch::measure
