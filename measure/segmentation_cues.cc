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
}

double WaterChroma(const SurfaceStats& s) {
  const double a = std::min(s.a, 0.0);  // green
  const double b = std::min(s.b, 0.0);  // blue
  return std::hypot(a, b);
}

bool MatchesOpenWater(const SurfaceStats& surface, const AppearanceReference& reference,
                      const SegmentationCueOptions& o) {
  const SurfaceStats& r = reference.open_water;
  const double sl = std::max(r.l_spread, o.reference_min_spread_l);
  const double sab = o.reference_min_spread_ab;
  const double dl = (surface.l - r.l) / sl;
  const double da = (surface.a - r.a) / sab;
  const double db = (surface.b - r.b) / sab;
  return std::sqrt(dl * dl + da * da + db * db) <= o.reference_water_sigmas;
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
