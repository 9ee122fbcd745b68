#include "measure/segmentation_cues.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace icewatch::measure {

namespace {

void Require(bool ok, const char* field, double value, const char* what) {
  if (!ok) {
    throw std::invalid_argument(std::string("SegmentationCueOptions.") + field + " = " +
                                std::to_string(value) + ": " + what);
  }
}

std::string Fixed(double v, int digits = 1) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

}  // namespace

void SegmentationCueOptions::Check() const {
  Require(water_min_chroma > 0, "water_min_chroma", water_min_chroma, "must be > 0");
  Require(neutral_max_chroma > 0, "neutral_max_chroma", neutral_max_chroma, "must be > 0");
  Require(context_band > 0 && context_band <= 1, "context_band", context_band, "must be in (0, 1]");
  Require(context_bright_quantile > 0.5 && context_bright_quantile < 1, "context_bright_quantile",
          context_bright_quantile, "must be in (0.5, 1)");
  Require(context_min_neutral_share > 0 && context_min_neutral_share <= 1,
          "context_min_neutral_share", context_min_neutral_share, "must be in (0, 1]");
  Require(context_snowy_share > 0 && context_snowy_share <= 1, "context_snowy_share",
          context_snowy_share, "must be in (0, 1]");
  Require(context_ice_margin_l > 0, "context_ice_margin_l", context_ice_margin_l, "must be > 0");
  Require(context_water_margin_l > context_ice_margin_l, "context_water_margin_l",
          context_water_margin_l, "must be > context_ice_margin_l");
  Require(bright_ice_min_l > 0 && bright_ice_min_l <= 100, "bright_ice_min_l", bright_ice_min_l,
          "must be in (0, 100]");
  Require(reference_water_sigmas > 0, "reference_water_sigmas", reference_water_sigmas,
          "must be > 0");
  Require(reference_min_spread_l > 0, "reference_min_spread_l", reference_min_spread_l,
          "must be > 0");
  Require(reference_min_spread_ab > 0, "reference_min_spread_ab", reference_min_spread_ab,
          "must be > 0");
  Require(reference_ice_margin_l > 0, "reference_ice_margin_l", reference_ice_margin_l,
          "must be > 0");
  Require(edge_split_min_dl > 0, "edge_split_min_dl", edge_split_min_dl, "must be > 0");
  Require(edge_split_min_fisher > 0, "edge_split_min_fisher", edge_split_min_fisher,
          "must be > 0");
  Require(edge_split_min_sharpness > 0 && edge_split_min_sharpness <= 1,
          "edge_split_min_sharpness", edge_split_min_sharpness, "must be in (0, 1]");
  Require(edge_split_detrend_quantile > 0 && edge_split_detrend_quantile <= 0.5,
          "edge_split_detrend_quantile", edge_split_detrend_quantile, "must be in (0, 0.5]");
  Require(edge_split_detrend_rows > 0 && edge_split_detrend_rows <= 0.5,
          "edge_split_detrend_rows", edge_split_detrend_rows, "must be in (0, 0.5]");
  Require(mirror_max_ratio >= 1, "mirror_max_ratio", mirror_max_ratio, "must be >= 1");
  Require(mirror_min_share > 0 && mirror_min_share <= 1, "mirror_min_share", mirror_min_share,
          "must be in (0, 1]");
}

double WaterChroma(const SurfaceStats& s) {
  const double a = std::min(s.a, 0.0);  // green
  const double b = std::min(s.b, 0.0);  // blue
  return std::hypot(a, b);
}

double OpenWaterDistance(const SurfaceStats& surface, const AppearanceReference& reference,
                         const SegmentationCueOptions& o) {
  const SurfaceStats& r = reference.open_water;
  const double sl = std::max(r.l_spread, o.reference_min_spread_l);
  const double sab = o.reference_min_spread_ab;
  const double dl = (surface.l - r.l) / sl;
  const double da = (surface.a - r.a) / sab;
  const double db = (surface.b - r.b) / sab;
  return std::sqrt(dl * dl + da * da + db * db);
}

bool MatchesOpenWater(const SurfaceStats& surface, const AppearanceReference& reference,
                      const SegmentationCueOptions& o) {
  return OpenWaterDistance(surface, reference, o) <= o.reference_water_sigmas;
}

namespace {

// Each row's level of l inside roi (quantile q), median-filtered over +-half rows; rows without
// enough ROI pixels take the nearest row's level.
std::vector<float> RowLevels(const cv::Mat1f& l, const cv::Mat1b& roi, double q, int half) {
  std::vector<float> level(static_cast<size_t>(l.rows), NAN), row;
  for (int r = 0; r < l.rows; ++r) {
    row.clear();
    for (int c = 0; c < l.cols; ++c) {
      if (roi(r, c)) row.push_back(l(r, c));
    }
    if (row.size() < 8) continue;
    auto it = row.begin() + static_cast<long>(q * static_cast<double>(row.size() - 1));
    std::nth_element(row.begin(), it, row.end());
    level[static_cast<size_t>(r)] = *it;
  }
  int last = -1;
  for (int r = 0; r < l.rows; ++r) {
    if (!std::isnan(level[static_cast<size_t>(r)])) {
      for (int k = last + 1; k < r; ++k) {
        level[static_cast<size_t>(k)] =
            last < 0 || r - k < k - last ? level[static_cast<size_t>(r)]
                                         : level[static_cast<size_t>(last)];
      }
      last = r;
    }
  }
  for (int k = last + 1; k < l.rows && last >= 0; ++k) {
    level[static_cast<size_t>(k)] = level[static_cast<size_t>(last)];
  }
  if (last < 0) return level;
  std::vector<float> out(level.size());
  for (int r = 0; r < l.rows; ++r) {
    row.clear();
    for (int k = std::max(0, r - half); k <= std::min(l.rows - 1, r + half); ++k) {
      row.push_back(level[static_cast<size_t>(k)]);
    }
    auto it = row.begin() + static_cast<long>(row.size() / 2);
    std::nth_element(row.begin(), it, row.end());
    out[static_cast<size_t>(r)] = *it;
  }
  return out;
}

double Quantile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  auto it = v.begin() + static_cast<long>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), it, v.end());
  return *it;
}

// Two-means threshold of v (isodata), started at the midpoint of the 5th and 95th percentiles.
double TwoMeansThreshold(const std::vector<float>& v) {
  double t = 0.5 * (Quantile(v, 0.05) + Quantile(v, 0.95));
  for (int it = 0; it < 30; ++it) {
    double s[2] = {0, 0};
    long n[2] = {0, 0};
    for (float x : v) {
      const int k = x >= t ? 1 : 0;
      s[k] += x;
      ++n[k];
    }
    if (n[0] == 0 || n[1] == 0) break;
    const double nt = 0.5 * (s[0] / n[0] + s[1] / n[1]);
    if (std::abs(nt - t) < 1e-3) break;
    t = nt;
  }
  return t;
}

// |grad L*| per pixel after a 5x5 Gaussian (sigma 1), and the ROI eroded by 3 px (where the
// gradient does not see the ROI's own border).
void GradientAndInterior(const cv::Mat1f& l, const cv::Mat1b& roi, cv::Mat1f* grad,
                         cv::Mat1b* interior) {
  cv::Mat1f smooth, gx, gy;
  cv::GaussianBlur(l, smooth, cv::Size(5, 5), 1.0);
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  cv::magnitude(gx, gy, *grad);
  cv::erode(roi, *interior, cv::Mat(), cv::Point(-1, -1), 3);
}

// The gradient on the boundary of side: interior pixels whose 4-neighbours are on both sides.
std::vector<float> BoundaryGradients(const cv::Mat1f& grad, const cv::Mat1b& interior,
                                     const cv::Mat1b& side) {
  std::vector<float> g;
  for (int r = 1; r + 1 < side.rows; ++r) {
    for (int c = 1; c + 1 < side.cols; ++c) {
      if (!interior(r, c)) continue;
      const unsigned char k = side(r, c);
      if (side(r - 1, c) != k || side(r + 1, c) != k || side(r, c - 1) != k ||
          side(r, c + 1) != k) {
        g.push_back(grad(r, c));
      }
    }
  }
  return g;
}

// One try of the edge split on value v (l or its residual), judged with the gradient of l.
BrightnessEdgeSplit TryEdgeSplit(const cv::Mat1f& v, const cv::Mat1f& grad, const cv::Mat1b& roi,
                                 const cv::Mat1b& interior, double min_share,
                                 const SegmentationCueOptions& o) {
  BrightnessEdgeSplit s;
  std::vector<float> vals;
  for (int r = 0; r < v.rows; ++r) {
    for (int c = 0; c < v.cols; ++c) {
      if (roi(r, c)) vals.push_back(v(r, c));
    }
  }
  if (vals.size() < 50) {
    s.why = "roi too small";
    return s;
  }
  s.threshold = TwoMeansThreshold(vals);
  std::vector<float> hi, lo;
  for (float x : vals) (x >= s.threshold ? hi : lo).push_back(x);
  s.ice_share = static_cast<double>(hi.size()) / static_cast<double>(vals.size());
  if (std::min(s.ice_share, 1.0 - s.ice_share) < min_share) {
    s.why = "one side too small";
    return s;
  }
  const double spread_hi = (Quantile(hi, 0.9) - Quantile(hi, 0.1)) / 2.56;
  const double spread_lo = (Quantile(lo, 0.9) - Quantile(lo, 0.1)) / 2.56;
  s.contrast = Quantile(hi, 0.5) - Quantile(lo, 0.5);
  s.fisher = s.contrast / std::sqrt(0.5 * (spread_hi * spread_hi + spread_lo * spread_lo) + 1e-6);
  s.ice = cv::Mat1b(v.size(), static_cast<unsigned char>(0));
  for (int r = 0; r < v.rows; ++r) {
    for (int c = 0; c < v.cols; ++c) {
      if (roi(r, c) && v(r, c) >= s.threshold) s.ice(r, c) = 255;
    }
  }
  const std::vector<float> g = BoundaryGradients(grad, interior, s.ice);
  s.sharpness = g.empty() || s.contrast <= 0 ? 0.0 : Quantile(g, 0.5) / s.contrast;
  if (s.contrast < o.edge_split_min_dl) {
    s.why = "no brightness contrast (" + Fixed(s.contrast) + " L*)";
  } else if (s.fisher < o.edge_split_min_fisher) {
    s.why = "sides overlap (Fisher " + Fixed(s.fisher) + ")";
  } else if (s.sharpness < o.edge_split_min_sharpness) {
    s.why = "no edge between the sides (a brightness ramp, sharpness " + Fixed(s.sharpness, 3) +
            "/px)";
  } else {
    s.ok = true;
  }
  return s;
}

}  // namespace

BrightnessEdgeSplit FindBrightnessEdgeSplit(const cv::Mat1f& l, const cv::Mat1b& roi,
                                            double min_share, const SegmentationCueOptions& o) {
  cv::Mat1f grad;
  cv::Mat1b interior;
  GradientAndInterior(l, roi, &grad, &interior);
  BrightnessEdgeSplit plain = TryEdgeSplit(l, grad, roi, interior, min_share, o);
  if (plain.ok) return plain;
  const int half = std::max(1, static_cast<int>(std::lround(o.edge_split_detrend_rows * l.rows)));
  const std::vector<float> level = RowLevels(l, roi, o.edge_split_detrend_quantile, half);
  cv::Mat1f residual(l.size(), 0.0f);
  for (int r = 0; r < l.rows; ++r) {
    if (std::isnan(level[static_cast<size_t>(r)])) continue;
    for (int c = 0; c < l.cols; ++c) residual(r, c) = l(r, c) - level[static_cast<size_t>(r)];
  }
  BrightnessEdgeSplit detrended = TryEdgeSplit(residual, grad, roi, interior, min_share, o);
  detrended.detrended = true;
  if (detrended.ok) return detrended;
  detrended.why = "plain: " + plain.why + "; detrended: " + detrended.why;
  return detrended;
}

double SplitBoundarySharpness(const cv::Mat1f& l, const cv::Mat1b& roi, const cv::Mat1b& ice,
                              double contrast) {
  if (!(contrast > 0.0) || l.empty() || l.size() != roi.size() || l.size() != ice.size()) {
    return 0.0;
  }
  cv::Mat1f grad;
  cv::Mat1b interior, side;
  GradientAndInterior(l, roi, &grad, &interior);
  cv::Mat1b inside = ice.clone();
  inside.setTo(0, roi == 0);
  inside.setTo(255, inside != 0);
  cv::medianBlur(inside, side, 5);
  const std::vector<float> g = BoundaryGradients(grad, interior, side);
  return g.empty() ? 0.0 : Quantile(g, 0.5) / contrast;
}

double MirrorShare(const cv::Mat1f& l, const cv::Mat1b& roi, const cv::Mat1b& dark,
                   double dark_above_l, const SegmentationCueOptions& o) {
  long dark_px = 0, mirrored = 0;
  for (int c = 0; c < roi.cols; ++c) {
    int top = -1;
    for (int r = 0; r < roi.rows; ++r) {
      if (roi(r, c)) {
        top = r;
        break;
      }
    }
    if (top < 0) continue;
    int below = 0;
    for (int r = top; r < roi.rows && roi(r, c) && dark(r, c); ++r) ++below;
    int above = 0;
    for (int r = top - 1; r >= 0 && !roi(r, c) && l(r, c) < dark_above_l; --r) ++above;
    const bool mirror = below > 0 && below <= o.mirror_max_ratio * above + 2.0;
    for (int r = top; r < roi.rows; ++r) {
      if (!roi(r, c) || !dark(r, c)) continue;
      ++dark_px;
      if (mirror && r < top + below) ++mirrored;
    }
  }
  return dark_px > 0 ? static_cast<double>(mirrored) / static_cast<double>(dark_px) : 0.0;
}

SurfaceDecision DecideOneClassSurface(const SurfaceStats& s, const ShoreContext& context,
                                      const AppearanceReference* reference,
                                      const SegmentationCueOptions& o) {
  SurfaceDecision d;
  const std::string stats = "L* " + Fixed(s.l) + ", a* " + Fixed(s.a) + ", b* " + Fixed(s.b);
  if (reference != nullptr && reference->frames > 0) {
    const SurfaceStats& r = reference->open_water;
    if (MatchesOpenWater(s, *reference, o)) {
      d.verdict = SurfaceVerdict::kWater;
      d.why = "matches the station's open-water reference (L* " + Fixed(r.l) + "): water";
      return d;
    }
    const double margin = o.reference_ice_margin_l + std::max(r.l_spread, o.reference_min_spread_l);
    if (s.l >= r.l + margin && s.b >= r.b - o.reference_min_spread_ab) {
      d.verdict = SurfaceVerdict::kIce;
      d.why = "brighter than the station's open water (L* " + Fixed(s.l) + " vs " + Fixed(r.l) +
              "): ice";
      return d;
    }
    // Neither: fall through to the frame's own evidence.
  }
  const double chroma = WaterChroma(s);
  if (chroma >= o.water_min_chroma) {
    d.verdict = SurfaceVerdict::kWater;
    d.why = "blue/green (chroma " + Fixed(chroma) + "): water";
    return d;
  }
  if (context.has_bright_neutral) {
    const double below = context.bright_l - s.l;
    if (context.snowy && below <= o.context_ice_margin_l) {
      d.verdict = SurfaceVerdict::kIce;
      d.why = "as bright as the snow around it (" + stats + "; shore L* " +
              Fixed(context.bright_l) + "): ice";
      return d;
    }
    if (context.snowy && below >= o.context_water_margin_l) {
      d.verdict = SurfaceVerdict::kWater;
      d.why = "far darker than the snow around it (" + stats + "; shore L* " +
              Fixed(context.bright_l) + "): water";
      return d;
    }
  }
  const bool neutral = std::hypot(s.a, s.b) <= o.neutral_max_chroma;
  if (neutral && s.l >= o.bright_ice_min_l) {
    d.verdict = SurfaceVerdict::kIce;
    d.why = "bright and neutral (" + stats + "): ice";
    return d;
  }
  d.verdict = SurfaceVerdict::kUndecided;
  d.why = "one surface, weak evidence (" + stats + "): undecided";
  return d;
}

ShoreContext MeasureShoreContext(const cv::Mat& bgr, const cv::Mat1b& roi, double roi_median_l,
                                 const SegmentationCueOptions& o) {
  ShoreContext c;
  if (bgr.empty() || roi.empty()) return c;
  const int radius = std::max(2, static_cast<int>(std::lround(o.context_band * bgr.cols)));
  cv::Mat1b band;
  cv::dilate(roi, band,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1)));
  band.setTo(0, roi != 0);
  std::vector<cv::Point> pts;
  cv::findNonZero(band, pts);
  c.band_pixels = static_cast<long>(pts.size());
  if (pts.empty()) return c;
  const size_t step = std::max<size_t>(1, pts.size() / 20000);
  cv::Mat px(1, static_cast<int>((pts.size() + step - 1) / step), CV_8UC3);
  for (size_t i = 0, k = 0; i < pts.size(); i += step, ++k) {
    px.at<cv::Vec3b>(0, static_cast<int>(k)) = bgr.at<cv::Vec3b>(pts[i]);
  }
  cv::Mat lab;
  cv::cvtColor(px, lab, cv::COLOR_BGR2Lab);
  std::vector<float> neutral_l;
  for (int i = 0; i < lab.cols; ++i) {
    const cv::Vec3b v = lab.at<cv::Vec3b>(0, i);
    const double a = v[1] - 128.0, b = v[2] - 128.0;
    if (std::hypot(a, b) <= o.neutral_max_chroma) neutral_l.push_back(v[0] * 100.0f / 255.0f);
  }
  c.neutral_pixels = static_cast<long>(neutral_l.size() * step);
  if (neutral_l.empty()) return c;
  auto bright = neutral_l.begin() + static_cast<long>(o.context_bright_quantile *
                                                      static_cast<double>(neutral_l.size() - 1));
  std::nth_element(neutral_l.begin(), bright, neutral_l.end());
  c.bright_l = *bright;
  const auto near = std::count_if(neutral_l.begin(), neutral_l.end(), [&](float l) {
    return l >= c.bright_l - o.context_ice_margin_l;
  });
  c.near_bright_share = static_cast<double>(near) / static_cast<double>(neutral_l.size());
  const double share = static_cast<double>(neutral_l.size()) / lab.cols;
  c.has_bright_neutral = share >= o.context_min_neutral_share && c.bright_l > roi_median_l;
  c.snowy = c.has_bright_neutral && c.near_bright_share >= o.context_snowy_share;
  return c;
}

void AddToReference(const SurfaceStats& w, AppearanceReference* ref) {
  const double n = ref->frames;
  auto mix = [n](double old, double v) { return (old * n + v) / (n + 1.0); };
  SurfaceStats& r = ref->open_water;
  r.pixels += w.pixels;
  r.l = mix(r.l, w.l);
  r.l_spread = mix(r.l_spread, w.l_spread);
  r.a = mix(r.a, w.a);
  r.b = mix(r.b, w.b);
  r.texture = mix(r.texture, w.texture);
  ++ref->frames;
}

const AppearanceReference* AppearanceStore::Find(const std::string& station,
                                                 const std::string& camera) const {
  const auto it = refs_.find({station, camera});
  return it == refs_.end() ? nullptr : &it->second;
}

void AppearanceStore::AddOpenWater(const std::string& station, const std::string& camera,
                                   const SurfaceStats& open_water) {
  if (open_water.pixels <= 0) return;
  AddToReference(open_water, &refs_[{station, camera}]);
}

}  // namespace icewatch::measure
