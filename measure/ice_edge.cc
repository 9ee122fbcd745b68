#include "measure/ice_edge.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "measure/segmentation.h"

namespace icewatch::measure {

namespace {

void Require(bool ok, const char* field, double value, const char* what) {
  if (!ok) {
    throw std::invalid_argument(std::string("IceEdgeOptions.") + field + " = " +
                                std::to_string(value) + ": " + what);
  }
}

// Bilinear sample of a float image, clamped at the border.
float Sample(const cv::Mat1f& img, double x, double y) {
  x = std::clamp(x, 0.0, img.cols - 1.001);
  y = std::clamp(y, 0.0, img.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const float* r0 = img[y0];
  const float* r1 = img[y0 + 1];
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

bool TouchesLabel(const cv::Mat1b& mask, int x, int y, unsigned char label) {
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int yy = y + dy, xx = x + dx;
      if (yy < 0 || xx < 0 || yy >= mask.rows || xx >= mask.cols) continue;
      if (mask(yy, xx) == label) return true;
    }
  }
  return false;
}

// Douglas-Peucker on [first, last], marking kept points.
void Simplify(const std::vector<cv::Point2d>& p, size_t first, size_t last, double tol,
              std::vector<bool>& keep) {
  if (last <= first + 1) return;
  const cv::Point2d a = p[first], b = p[last];
  const cv::Point2d ab = b - a;
  const double len = std::hypot(ab.x, ab.y);
  double worst = -1;
  size_t idx = first;
  for (size_t i = first + 1; i < last; ++i) {
    const cv::Point2d ap = p[i] - a;
    const double d =
        len > 1e-9 ? std::abs(ab.x * ap.y - ab.y * ap.x) / len : std::hypot(ap.x, ap.y);
    if (d > worst) {
      worst = d;
      idx = i;
    }
  }
  if (worst > tol) {
    keep[idx] = true;
    Simplify(p, first, idx, tol, keep);
    Simplify(p, idx, last, tol, keep);
  }
}

}  // namespace

void IceEdgeOptions::Check() const {
  Require(mask_sigma_px > 0.3 && mask_sigma_px <= 10, "mask_sigma_px", mask_sigma_px,
          "must be in (0.3, 10]");
  Require(search_px >= 0 && search_px <= 30, "search_px", search_px, "must be in [0, 30]");
  Require(full_contrast > 0, "full_contrast", full_contrast, "must be > 0");
  Require(simplify_px >= 0, "simplify_px", simplify_px, "must be >= 0");
  Require(min_points >= 2, "min_points", min_points, "must be >= 2");
}

std::vector<EdgePolyline> ExtractIceEdge(const cv::Mat1b& mask, const cv::Mat& gray_in,
                                         const IceEdgeOptions& options) {
  options.Check();
  if (mask.empty()) throw std::invalid_argument("ExtractIceEdge: empty mask");
  if (!gray_in.empty() && (gray_in.size() != mask.size() || gray_in.type() != CV_8U)) {
    throw std::invalid_argument("ExtractIceEdge: gray image must be CV_8U of the mask's size");
  }
  std::vector<EdgePolyline> out;
  // Bounding box of the transition (ice pixels with a water pixel among their 8 neighbours), in
  // one pass over the mask: full-frame compare / dilate / and temporaries cost more than the
  // rest of the extraction.
  int bx0 = mask.cols, by0 = mask.rows, bx1 = -1, by1 = -1;
  for (int r = 0; r < mask.rows; ++r) {
    const unsigned char* up = mask.ptr(std::max(r - 1, 0));
    const unsigned char* mid = mask.ptr(r);
    const unsigned char* dn = mask.ptr(std::min(r + 1, mask.rows - 1));
    // Rows without ice skip quickly.
    if (std::memchr(mid, kSegIce, static_cast<size_t>(mask.cols)) == nullptr) continue;
    for (int c = 0; c < mask.cols; ++c) {
      if (mid[c] != kSegIce) continue;
      const int c0 = std::max(c - 1, 0), c1 = std::min(c + 1, mask.cols - 1);
      bool water = false;
      for (int k = c0; k <= c1 && !water; ++k) {
        water = up[k] == kSegWater || mid[k] == kSegWater || dn[k] == kSegWater;
      }
      if (!water) continue;
      bx0 = std::min(bx0, c);
      bx1 = std::max(bx1, c);
      by0 = std::min(by0, r);
      by1 = std::max(by1, r);
    }
  }
  if (bx1 < 0) return out;
  cv::Rect box(bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1);
  const int margin = static_cast<int>(std::ceil(3 * options.mask_sigma_px + options.search_px)) + 3;
  box.x -= margin;
  box.y -= margin;
  box.width += 2 * margin;
  box.height += 2 * margin;
  box &= cv::Rect(0, 0, mask.cols, mask.rows);
  const cv::Mat1b ice = mask(box) == kSegIce;

  // Smooth ice indicator normalised over decided pixels, so the ROI border adds no edge.
  // The float indicators in one pass, with the values convertTo gives 0 and 255 at 1/255 scale;
  // the ratio likewise (the temporaries of the matrix expressions were a third of the stage).
  cv::Mat1f ice_f(box.size()), valid_f(box.size());
  {
    cv::Mat1b levels(1, 2);
    levels(0, 0) = 0;
    levels(0, 1) = 255;
    cv::Mat1f as_float;
    levels.convertTo(as_float, CV_32F, 1.0 / 255.0);
    const float off = as_float(0, 0), on = as_float(0, 1);
    for (int r = 0; r < box.height; ++r) {
      const unsigned char* m = mask.ptr(box.y + r) + box.x;
      float* pi = ice_f[r];
      float* pv = valid_f[r];
      for (int c = 0; c < box.width; ++c) {
        pi[c] = m[c] == kSegIce ? on : off;
        pv[c] = m[c] != kSegOutside ? on : off;
      }
    }
  }
  cv::GaussianBlur(ice_f, ice_f, cv::Size(), options.mask_sigma_px);
  cv::GaussianBlur(valid_f, valid_f, cv::Size(), options.mask_sigma_px);
  cv::Mat1f s(box.size());
  for (int r = 0; r < box.height; ++r) {
    const float* pi = ice_f[r];
    const float* pv = valid_f[r];
    float* o = s[r];
    for (int c = 0; c < box.width; ++c) o[c] = pi[c] / std::max(pv[c], 1e-3f);
  }
  cv::Mat1f gray;
  if (!gray_in.empty()) {
    gray_in(box).convertTo(gray, CV_32F);
    cv::GaussianBlur(gray, gray, cv::Size(), 1.0);
  }

  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(ice, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  const cv::Mat1b mask_box = mask(box);
  for (const auto& contour : contours) {
    const size_t n = contour.size();
    std::vector<bool> on(n);
    for (size_t i = 0; i < n; ++i)
      on[i] = TouchesLabel(mask_box, contour[i].x, contour[i].y, kSegWater);
    // Start at a point that is off the transition so runs do not wrap (closed contours that are
    // all transition start anywhere).
    size_t start = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!on[i]) {
        start = i;
        break;
      }
    }
    std::vector<std::vector<cv::Point>> runs;
    std::vector<cv::Point> cur;
    for (size_t k = 0; k <= n; ++k) {
      const size_t i = (start + k) % n;
      if (k < n && on[i]) {
        cur.push_back(contour[i]);
      } else if (!cur.empty()) {
        runs.push_back(std::move(cur));
        cur.clear();
      }
    }
    for (const auto& run : runs) {
      if (static_cast<int>(run.size()) < options.min_points) continue;
      EdgePolyline pl;
      for (const cv::Point& p : run) {
        // Normal from the indicator's gradient (points from ice into water).
        const double gx = Sample(s, p.x + 1, p.y) - Sample(s, p.x - 1, p.y);
        const double gy = Sample(s, p.x, p.y + 1) - Sample(s, p.x, p.y - 1);
        const double gn = std::hypot(gx, gy);
        if (gn < 1e-4) continue;
        const cv::Point2d nrm(-gx / gn, -gy / gn);
        // Sub-pixel 0.5 crossing of the indicator along the normal.
        cv::Point2d q(p.x, p.y);
        double prev_t = -2.0, prev_v = Sample(s, p.x + prev_t * nrm.x, p.y + prev_t * nrm.y) - 0.5;
        for (double t = -1.75; t <= 2.0 + 1e-9; t += 0.25) {
          const double v = Sample(s, p.x + t * nrm.x, p.y + t * nrm.y) - 0.5;
          if (prev_v >= 0 && v < 0) {
            const double tc = prev_t + 0.25 * prev_v / (prev_v - v);
            q = cv::Point2d(p.x + tc * nrm.x, p.y + tc * nrm.y);
            break;
          }
          prev_t = t;
          prev_v = v;
        }
        double conf = std::min(1.0, gn * 2.0 * options.mask_sigma_px);
        if (!gray.empty() && options.search_px > 0) {
          // Strongest intensity step along the normal near the mask edge, parabola-refined.
          // Unit steps with a +-1 px central difference: bilinear samples at half steps would
          // make the profile's derivative flat-topped and bias the parabola.
          const int steps = static_cast<int>(options.search_px);
          std::vector<double> d(static_cast<size_t>(2 * steps + 1));
          for (int k = -steps; k <= steps; ++k) {
            const double x = q.x + k * nrm.x, y = q.y + k * nrm.y;
            d[static_cast<size_t>(k + steps)] = 0.5 * std::abs(Sample(gray, x + nrm.x, y + nrm.y) -
                                                               Sample(gray, x - nrm.x, y - nrm.y));
          }
          const size_t best = static_cast<size_t>(std::max_element(d.begin(), d.end()) - d.begin());
          double t_best = static_cast<double>(best) - steps;
          if (best > 0 && best + 1 < d.size()) {
            const double a = d[best - 1], b = d[best], c = d[best + 1];
            const double den = a - 2 * b + c;
            if (den < 0) t_best += 0.5 * (a - c) / den;
          }
          const double contrast = std::min(1.0, d[best] / options.full_contrast);
          const double agree =
              std::exp(-std::pow(t_best / std::max(1.0, 0.5 * options.search_px), 2));
          // Move onto the image edge only where it is clear; else keep the mask edge.
          if (options.move_to_gradient && contrast > 0.3) q += nrm * t_best;
          conf = std::clamp(contrast * (0.5 + 0.5 * agree), 0.0, 1.0);
        }
        pl.points.emplace_back(q.x + box.x, q.y + box.y);
        pl.confidence.push_back(conf);
      }
      if (static_cast<int>(pl.points.size()) < options.min_points) continue;
      if (options.simplify_px > 0) {
        std::vector<bool> keep(pl.points.size(), false);
        keep.front() = keep.back() = true;
        Simplify(pl.points, 0, pl.points.size() - 1, options.simplify_px, keep);
        EdgePolyline simple;
        // A kept point carries the mean confidence of the span it stands for.
        double acc = 0;
        int cnt = 0;
        for (size_t i = 0; i < pl.points.size(); ++i) {
          acc += pl.confidence[i];
          ++cnt;
          if (keep[i]) {
            simple.points.push_back(pl.points[i]);
            simple.confidence.push_back(acc / cnt);
            acc = 0;
            cnt = 0;
          }
        }
        pl = std::move(simple);
      }
      out.push_back(std::move(pl));
    }
  }
  return out;
}

std::vector<double> EdgeDistancesToMask(const std::vector<EdgePolyline>& polylines,
                                        const cv::Mat1b& reference, unsigned char ref_ice,
                                        unsigned char ref_water) {
  // Pixels on either side of a reference transition. For a point at signed offset p from the
  // true boundary (which lies between the two sides' pixel centres), max(d_ice, d_water) - 0.5
  // = |p|, where d_* is the distance to the nearest pixel of that side.
  cv::Mat1b ice = reference == ref_ice, water = reference == ref_water;
  cv::Mat1b ice_d, water_d;
  const cv::Mat cross = cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3));
  cv::dilate(ice, ice_d, cross);
  cv::dilate(water, water_d, cross);
  const cv::Mat1b ice_side = ice & water_d, water_side = water & ice_d;
  std::vector<double> out;
  if (cv::countNonZero(ice_side) == 0) {
    for (const auto& pl : polylines) out.insert(out.end(), pl.points.size(), 1e9);
    return out;
  }
  cv::Mat1f dist_ice, dist_water;
  cv::distanceTransform(~ice_side, dist_ice, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::distanceTransform(~water_side, dist_water, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  for (const auto& pl : polylines) {
    for (const auto& p : pl.points) {
      const double d = std::max(Sample(dist_ice, p.x, p.y), Sample(dist_water, p.x, p.y));
      out.push_back(std::max(0.0, d - 0.5));
    }
  }
  return out;
}

}  // namespace icewatch::measure
