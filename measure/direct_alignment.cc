#include "measure/direct_alignment.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace icewatch::measure::internal {

namespace {

// One selected keyframe pixel: position (level pixels), smoothed value and the Jacobian of the
// value w.r.t. (rotation about the level centre [rad], tx, ty).
struct Sel {
  float x, y, t, j0, j1, j2;
};

template <typename T>
inline bool Bilinear(const cv::Mat_<T>& img, double x, double y, float& v) {
  if (!(x >= 0.0 && y >= 0.0 && x < img.cols - 1 && y < img.rows - 1)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const T* r0 = img[y0] + x0;
  const T* r1 = img[y0 + 1] + x0;
  const float top = r0[0] + fx * static_cast<float>(r0[1] - r0[0]);
  const float bottom = r1[0] + fx * static_cast<float>(r1[1] - r1[0]);
  v = top + fy * (bottom - top);
  return true;
}

// The masked pixels of the smoothed keyframe with the strongest horizontal or vertical gradients
// (about max_points / 2 of each): ranking by the gradient's magnitude alone picks mostly the
// horizontal structure of a shore strip and starves the horizontal motion (pan) of information.
// The thresholds come from a subsample: a full sort of a megapixel costs more than the alignment.
template <typename T>
std::vector<Sel> SelectPixels(const cv::Mat_<T>& key, const cv::Mat1b& mask, double cx, double cy,
                              int max_points) {
  constexpr int kStride = 7;
  std::vector<float> sub_x, sub_y;
  long candidates = 0;
  for (int r = 1; r + 1 < key.rows; ++r) {
    const unsigned char* m = mask[r];
    const T* t = key[r];
    const T* up = key[r - 1];
    const T* dn = key[r + 1];
    for (int c = 1; c + 1 < key.cols; ++c) {
      if (!m[c] || candidates++ % kStride != 0) continue;
      sub_x.push_back(std::abs(static_cast<float>(t[c + 1]) - static_cast<float>(t[c - 1])));
      sub_y.push_back(std::abs(static_cast<float>(dn[c]) - static_cast<float>(up[c])));
    }
  }
  const size_t keep_sub = static_cast<size_t>(max_points / 2 / kStride);
  const auto threshold = [&](std::vector<float>& v) {
    float thr = 1e-6f;
    if (keep_sub > 0 && v.size() > keep_sub) {
      auto nth = v.end() - static_cast<long>(keep_sub);
      std::nth_element(v.begin(), nth, v.end());
      thr = std::max(thr, *nth);
    }
    return thr;
  };
  const float thr_x = threshold(sub_x), thr_y = threshold(sub_y);
  std::vector<Sel> out;
  out.reserve(static_cast<size_t>(max_points) * 5 / 4 + 64);
  for (int r = 1; r + 1 < key.rows; ++r) {
    const unsigned char* m = mask[r];
    const T* t = key[r];
    const T* up = key[r - 1];
    const T* dn = key[r + 1];
    for (int c = 1; c + 1 < key.cols; ++c) {
      if (!m[c]) continue;
      const float dx2 = static_cast<float>(t[c + 1]) - static_cast<float>(t[c - 1]);
      const float dy2 = static_cast<float>(dn[c]) - static_cast<float>(up[c]);
      if (std::abs(dx2) <= thr_x && std::abs(dy2) <= thr_y) continue;
      const float gx = 0.5f * dx2, gy = 0.5f * dy2;
      const float dx = static_cast<float>(c - cx), dy = static_cast<float>(r - cy);
      out.push_back({static_cast<float>(c), static_cast<float>(r), static_cast<float>(t[c]),
                     gx * -dy + gy * dx, gx, gy});
    }
  }
  return out;
}

// Euclidean motion about (cx, cy) as a 3x3 homogeneous matrix.
Eigen::Matrix3d Euclid(double theta, double tx, double ty, double cx, double cy) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix3d m;
  m << c, -s, cx - c * cx + s * cy + tx, s, c, cy - s * cx - c * cy + ty, 0, 0, 1;
  return m;
}

struct LevelOutcome {
  bool ok = false;
  double correlation = 0.0;
};

// Gauss-Newton on one level; w maps keyframe pixels to frame pixels (level coordinates).
template <typename T>
LevelOutcome AlignLevel(const std::vector<Sel>& sel, const cv::Mat_<T>& frame, double cx, double cy,
                        int max_iterations, double eps_px, Eigen::Matrix3d& w) {
  LevelOutcome out;
  double radius = 1.0;
  for (const Sel& p : sel) {
    radius = std::max(radius, std::hypot(p.x - cx, p.y - cy));
  }
  std::vector<float> val(sel.size());
  std::vector<unsigned char> valid(sel.size());
  for (int it = 0; it < max_iterations; ++it) {
    const double a00 = w(0, 0), a01 = w(0, 1), a02 = w(0, 2);
    const double a10 = w(1, 0), a11 = w(1, 1), a12 = w(1, 2);
    double si = 0, sii = 0, st = 0, sit = 0, stt = 0;
    long n = 0;
    for (size_t i = 0; i < sel.size(); ++i) {
      const Sel& p = sel[i];
      float v;
      valid[i] = Bilinear(frame, a00 * p.x + a01 * p.y + a02, a10 * p.x + a11 * p.y + a12, v);
      if (!valid[i]) continue;
      val[i] = v;
      si += v;
      sii += static_cast<double>(v) * v;
      st += p.t;
      sit += static_cast<double>(v) * p.t;
      stt += static_cast<double>(p.t) * p.t;
      ++n;
    }
    if (n < 16 || static_cast<size_t>(n) < sel.size() / 4) return out;  // moved off the land
    // Gain and bias that best map the frame's values onto the keyframe's (exposure changes).
    const double mi = si / n, mt = st / n;
    const double vi = sii / n - mi * mi, vt = stt / n - mt * mt, cit = sit / n - mi * mt;
    if (vi <= 1e-9 || vt <= 1e-9) return out;
    out.correlation = cit / std::sqrt(vi * vt);
    const double gain = cit / vi, bias = mt - gain * mi;
    // The normal equations' six distinct sums written out: Eigen's rankUpdate is a call per
    // point, and this loop runs over every selected point in every iteration.
    double h00 = 0, h01 = 0, h02 = 0, h11 = 0, h12 = 0, h22 = 0, g0 = 0, g1 = 0, g2 = 0;
    for (size_t i = 0; i < sel.size(); ++i) {
      if (!valid[i]) continue;
      const Sel& p = sel[i];
      const double e = gain * val[i] + bias - p.t;
      const double j0 = p.j0, j1 = p.j1, j2 = p.j2;
      h00 += j0 * j0;
      h01 += j0 * j1;
      h02 += j0 * j2;
      h11 += j1 * j1;
      h12 += j1 * j2;
      h22 += j2 * j2;
      g0 += e * j0;
      g1 += e * j1;
      g2 += e * j2;
    }
    Eigen::Matrix3d h;
    h << h00, h01, h02, h01, h11, h12, h02, h12, h22;
    const Eigen::Vector3d g(g0, g1, g2);
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(h);
    if (ldlt.info() != Eigen::Success || !(std::abs(ldlt.vectorD().minCoeff()) > 1e-9)) return out;
    const Eigen::Vector3d dp = ldlt.solve(g);
    if (!dp.allFinite()) return out;
    // Inverse compositional update: W <- W o dW^-1.
    w = w * Euclid(dp(0), dp(1), dp(2), cx, cy).inverse();
    const double step = std::abs(dp(0)) * radius + std::max(std::abs(dp(1)), std::abs(dp(2)));
    if (step < eps_px) break;
  }
  out.ok = true;
  return out;
}

template <typename T>
LevelOutcome SelectAndAlign(const cv::Mat_<T>& key, const cv::Mat_<T>& frame, const cv::Mat1b& mask,
                            int points, const DirectAlignOptions& o, Eigen::Matrix3d& w,
                            size_t& n_sel) {
  const double cx = 0.5 * (key.cols - 1), cy = 0.5 * (key.rows - 1);
  const std::vector<Sel> sel = SelectPixels(key, mask, cx, cy, points);
  n_sel = sel.size();
  if (n_sel < 32) return {};
  return AlignLevel(sel, frame, cx, cy, o.max_iterations, o.eps_px, w);
}

}  // namespace

DirectAlignResult AlignEuclidean(const cv::Mat& keyframe, const cv::Mat& frame,
                                 const cv::Mat& mask, const DirectAlignOptions& o) {
  DirectAlignResult res;
  // 8-bit pyramids (fast); each level is smoothed once, below.
  std::vector<cv::Mat> key_pyr{keyframe}, frame_pyr{frame};
  std::vector<cv::Mat1b> mask_pyr{mask};
  for (int l = 1; l <= o.pyramid_levels; ++l) {
    cv::Mat k, f;
    cv::pyrDown(key_pyr.back(), k);
    if (k.cols < 32 || k.rows < 32) break;
    cv::pyrDown(frame_pyr.back(), f);
    cv::Mat1b m;
    cv::resize(mask_pyr.back(), m, k.size(), 0, 0, cv::INTER_NEAREST);
    key_pyr.push_back(k);
    frame_pyr.push_back(f);
    mask_pyr.push_back(m);
  }
  const int top = static_cast<int>(key_pyr.size()) - 1;
  const int finest = std::min(o.finest_level, top);
  Eigen::Matrix3d w = Eigen::Matrix3d::Identity();
  w(0, 2) = o.initial_shift_px[0] / std::ldexp(1.0, top);
  w(1, 2) = o.initial_shift_px[1] / std::ldexp(1.0, top);
  bool any = false;
  for (int l = top; l >= finest; --l) {
    if (l != top) {
      w(0, 2) *= 2.0;
      w(1, 2) *= 2.0;
    }
    const auto li = static_cast<size_t>(l);
    // The same smoothing on both images (as ECC does): sub-pixel gradients need it on noise.
    // (8-bit: the rounding adds 0.3 grey levels of noise, far below the sensor's).
    // Coarse levels only give the start of the next: fewer pixels, 8-bit smoothing. The finest
    // level smooths in float: rounded 8-bit smoothing leaves the weak horizontal gradients of a
    // shore strip at 0 or 1 grey level, and pan came out 2 mdeg off.
    const bool fine = l == finest;
    const int pts = fine ? o.max_points : std::max(2000, o.max_points / 4);
    size_t n_sel = 0;
    LevelOutcome lo;
    if (fine) {
      cv::Mat1f ks, fs;
      key_pyr[li].convertTo(ks, CV_32F);
      frame_pyr[li].convertTo(fs, CV_32F);
      cv::GaussianBlur(ks, ks, cv::Size(5, 5), 0.0);
      cv::GaussianBlur(fs, fs, cv::Size(5, 5), 0.0);
      lo = SelectAndAlign(ks, fs, mask_pyr[li], pts, o, w, n_sel);
    } else {
      cv::Mat1b ks, fs;
      cv::GaussianBlur(key_pyr[li], ks, cv::Size(5, 5), 0.0);
      cv::GaussianBlur(frame_pyr[li], fs, cv::Size(5, 5), 0.0);
      lo = SelectAndAlign(ks, fs, mask_pyr[li], pts, o, w, n_sel);
    }
    if (n_sel < 32) {
      if (!fine) continue;  // too coarse for this land: start finer
      res.failure = "too few textured land pixels at pyramid level " + std::to_string(l);
      return res;
    }
    if (!lo.ok) {
      res.failure = "direct alignment diverged at pyramid level " + std::to_string(l);
      return res;
    }
    res.correlation = lo.correlation;
    any = true;
  }
  if (!any) {
    res.failure = "no pyramid level to align";
    return res;
  }
  for (int l = finest; l > 0; --l) {
    w(0, 2) *= 2.0;
    w(1, 2) *= 2.0;
  }
  res.key_to_frame = cv::Matx23d(w(0, 0), w(0, 1), w(0, 2), w(1, 0), w(1, 1), w(1, 2));
  res.ok = true;
  return res;
}

}  // namespace icewatch::measure::internal
