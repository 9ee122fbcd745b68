#include "measure/segmentation.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace icewatch::measure {

namespace {

void Require(bool ok, const char* field, double value, const char* what) {
  if (!ok) {
    throw std::invalid_argument(std::string("SegmentationOptions.") + field + " = " +
                                std::to_string(value) + ": " + what);
  }
}

// Per-pixel features on the work image, all in Lab L units so one distance fits them all.
struct Features {
  cv::Mat1f l, a, b, texture;
};

// Per-thread work buffers, reused across calls. Why: fresh multi-megabyte temporaries are
// returned to the kernel on free, and on the target VMs re-faulting their pages cost 50-65 ms per
// call, several times the arithmetic (measured with bench/refine_speed). Contents are only valid
// during one SegmentIce call on this thread.
// The *_buf members back the per-call window views (WindowOf).
struct Scratch {
  cv::Mat work, lab, lab_buf;
  cv::Mat1b roi, labels, ice8, grown, ice_full, bin, ice_w, grown_w, bin_buf, ice_w_buf,
      grown_w_buf;
  cv::Mat1i cc, cc_buf;
  cv::Mat1f weight, vw, v2w, sw, s1, s2;
  std::array<cv::Mat1f, 10> float_buf;
  Features f;
  std::vector<cv::Point> pts;
};

// A view of `win` in a work-sized buffer: reused across calls whatever the window (a window-sized
// allocation would fault fresh pages whenever the window changes). Filters on these views use
// BORDER_ISOLATED so that they never read the buffer outside the window.
template <typename M>
M WindowOf(M& buf, const cv::Size& work, const cv::Rect& win, int type) {
  if constexpr (std::is_same_v<M, cv::Mat>) {
    buf.create(work.height, work.width, type);
  } else {
    CV_Assert(type == buf.type());
    buf.create(work.height, work.width);
  }
  return buf(win);
}

Scratch& ThreadScratch() {
  thread_local Scratch s;
  return s;
}

// Masked local mean and std: land outside the ROI must not leak texture into the border.
// sc.weight, sc.vw = value * weight and sc.v2w = value * vw are filled by the caller.
void MaskedLocalStd(const cv::Size& size, int radius, Scratch& sc, cv::Mat1f& std_out) {
  const cv::Size k(2 * radius + 1, 2 * radius + 1);
  cv::Mat1f &sw = sc.sw, &s1 = sc.s1, &s2 = sc.s2;
  const int border = cv::BORDER_REFLECT | cv::BORDER_ISOLATED;
  cv::boxFilter(sc.weight, sw, CV_32F, k, cv::Point(-1, -1), true, border);
  cv::boxFilter(sc.vw, s1, CV_32F, k, cv::Point(-1, -1), true, border);
  cv::boxFilter(sc.v2w, s2, CV_32F, k, cv::Point(-1, -1), true, border);
  std_out.create(size);
  for (int r = 0; r < size.height; ++r) {
    const float* w = sw[r];
    const float* m1 = s1[r];
    const float* m2 = s2[r];
    float* o = std_out[r];
    for (int c = 0; c < size.width; ++c) {
      if (w[c] < 1e-3f) {
        o[c] = 0.f;
        continue;
      }
      const float mean = m1[c] / w[c];
      o[c] = std::sqrt(std::max(0.f, m2[c] / w[c] - mean * mean));
    }
  }
}

const Features& ComputeFeatures(const cv::Mat& bgr, const cv::Mat1b& roi, int radius, Scratch& sc) {
  // 8-bit Lab is several times faster than float; L is rescaled to 0..100, a/b centred on 0.
  cv::cvtColor(bgr, sc.lab, cv::COLOR_BGR2Lab);
  // One pass from Lab to the float planes and the texture products (split, four convertTo and
  // two multiplies were as many full passes). The 8-bit -> float maps are tables made by
  // convertTo itself, so every value is the one it gives.
  cv::Mat1b ramp(1, 256);
  for (int i = 0; i < 256; ++i) ramp(0, i) = static_cast<unsigned char>(i);
  cv::Mat1f lut_l, lut_ab, lut_w;
  ramp.convertTo(lut_l, CV_32F, 100.0 / 255.0);
  ramp.convertTo(lut_ab, CV_32F, 1.0, -128.0);
  ramp.convertTo(lut_w, CV_32F, 1.0 / 255.0);
  const float* tl = lut_l[0];
  const float* tab = lut_ab[0];
  const float* tw = lut_w[0];
  Features& f = sc.f;
  const cv::Size size = bgr.size();
  for (cv::Mat1f* m : {&f.l, &f.a, &f.b, &sc.weight, &sc.vw, &sc.v2w}) m->create(size);
  for (int r = 0; r < size.height; ++r) {
    const unsigned char* lab = sc.lab.ptr<unsigned char>(r);
    const unsigned char* m = roi[r];
    float *l = f.l[r], *a = f.a[r], *b = f.b[r];
    float *w = sc.weight[r], *vw = sc.vw[r], *v2w = sc.v2w[r];
    for (int c = 0; c < size.width; ++c) {
      l[c] = tl[lab[3 * static_cast<size_t>(c)]];
      a[c] = tab[lab[3 * static_cast<size_t>(c) + 1]];
      b[c] = tab[lab[3 * static_cast<size_t>(c) + 2]];
      w[c] = tw[m[c]];
      vw[c] = l[c] * w[c];
      v2w[c] = l[c] * vw[c];
    }
  }
  MaskedLocalStd(size, radius, sc, f.texture);
  return f;
}

// Feature vector of one pixel for the clustering: colour (blue-yellow b above all) carries the
// ice/water contrast; brightness is down-weighted because it drifts with range (sky reflection,
// fog); texture is compressed (sqrt) so glints do not dominate.
constexpr int kDims = 4;
inline void FeatureVector(const Features& f, const SegmentationOptions& o, int r, int c,
                          float* out) {
  out[0] = static_cast<float>(o.weight_l) * f.l(r, c);
  out[1] = static_cast<float>(o.weight_texture) * std::sqrt(f.texture(r, c));
  out[2] = static_cast<float>(o.weight_a) * f.a(r, c);
  out[3] = static_cast<float>(o.weight_b) * f.b(r, c);
}

// Removes connected components of `label` smaller than min_area by giving them `other`.
// bin, cc: work buffers.
// What keeps a small component from RemoveSmall: it touches the ROI's border (an 8-neighbour
// outside `roi`) and its mean of `value` is at most `max_mean`.
struct ShoreKeep {
  const cv::Mat1b* roi = nullptr;
  const cv::Mat1f* value = nullptr;
  double max_mean = 0.0;
};

// Whether an 8-neighbour of (r, c) lies outside the ROI (beyond the window's edge does not count).
bool NextToOutside(const cv::Mat1b& roi, int r, int c) {
  for (int rr = std::max(r - 1, 0); rr <= std::min(r + 1, roi.rows - 1); ++rr) {
    for (int col = std::max(c - 1, 0); col <= std::min(c + 1, roi.cols - 1); ++col) {
      if (roi(rr, col) == 0) return true;
    }
  }
  return false;
}

// True when component i of cc (bounding box x0..x1, y0..y1) satisfies `keep`.
bool KeptAtShore(const cv::Mat1i& cc, int i, int x0, int y0, int x1, int y1,
                 const ShoreKeep& keep) {
  bool touches = false;
  double sum = 0.0;
  long n = 0;
  for (int r = y0; r < y1; ++r) {
    const int* p = cc[r];
    const float* v = (*keep.value)[r];
    for (int c = x0; c < x1; ++c) {
      if (p[c] != i) continue;
      sum += v[c];
      ++n;
      touches = touches || NextToOutside(*keep.roi, r, c);
    }
  }
  return touches && n > 0 && sum / static_cast<double>(n) <= keep.max_mean;
}

void RemoveSmall(cv::Mat1b labels, unsigned char label, unsigned char other, int min_area,
                 cv::Mat1b bin, cv::Mat1i cc, const ShoreKeep& keep = {}) {
  cv::compare(labels, label, bin, cv::CMP_EQ);
  cv::Mat stats, centroids;
  const int n = cv::connectedComponentsWithStats(bin, cc, stats, centroids, 8, CV_32S);
  // Relabel inside each small component's bounding box only (most of the frame is in none).
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_area) continue;
    const int x0 = stats.at<int>(i, cv::CC_STAT_LEFT), y0 = stats.at<int>(i, cv::CC_STAT_TOP);
    const int x1 = x0 + stats.at<int>(i, cv::CC_STAT_WIDTH);
    const int y1 = y0 + stats.at<int>(i, cv::CC_STAT_HEIGHT);
    if (keep.roi != nullptr && KeptAtShore(cc, i, x0, y0, x1, y1, keep)) continue;
    for (int r = y0; r < y1; ++r) {
      const int* p = cc[r];
      unsigned char* o = labels[r];
      for (int c = x0; c < x1; ++c) {
        if (p[c] == i) o[c] = other;
      }
    }
  }
}

// Puts the components of `removed` (ice an opening took) back into *opened where they touch
// ice the opening kept and are at most max_area pixels.
void PutBackTouching(const cv::Mat1b& removed, int max_area, cv::Mat1b* opened) {
  if (cv::countNonZero(removed) == 0) return;
  cv::Mat1b kept_near;
  cv::dilate(*opened, kept_near, cv::Mat());
  cv::Mat1i cc;
  cv::Mat stats, centroids;
  const int n = cv::connectedComponentsWithStats(removed, cc, stats, centroids, 8, CV_32S);
  std::vector<unsigned char> touches(static_cast<std::size_t>(n), 0);
  for (int r = 0; r < cc.rows; ++r) {
    const int* l = cc[r];
    const unsigned char* kn = kept_near[r];
    for (int c = 0; c < cc.cols; ++c) {
      if (l[c] > 0 && kn[c] != 0) touches[l[c]] = 1;
    }
  }
  for (int r = 0; r < cc.rows; ++r) {
    const int* l = cc[r];
    unsigned char* o = (*opened)[r];
    for (int c = 0; c < cc.cols; ++c) {
      if (l[c] > 0 && touches[l[c]] && stats.at<int>(l[c], cv::CC_STAT_AREA) <= max_area) {
        o[c] = 255;
      }
    }
  }
}

// Ice that an opening with the land (outside roi) counted as ice keeps and the plain opening
// (`opened`) removed is put back into `opened` where it touches kept ice and is at most max_area.
void RescueShoreIce(const cv::Mat1b& ice, const cv::Mat1b& roi, const cv::Mat& kernel, int border,
                    int max_area, cv::Mat1b* opened) {
  cv::Mat1b shore_ice = ice.clone();
  shore_ice.setTo(255, roi == 0);
  cv::morphologyEx(shore_ice, shore_ice, cv::MORPH_OPEN, kernel, cv::Point(-1, -1), 1, border);
  PutBackTouching(shore_ice & roi & ~*opened, max_area, opened);
}

// One clustering attempt with k clusters. Two ways to read the clusters:
// - colour (tried first): the least blue cluster is the ice candidate and every other neutral
//   cluster is ice too (a wet, darker margin or the shaded part of a sheet: with k >= 3 it takes
//   a cluster of its own); water is what shows the sky's blue, the non-neutral clusters. Open
//   water mirrors the sky and shows its own blue-brown depth while ice and snow scatter
//   neutrally; brightness is no guide on its own (at grazing angles far water reflects the bright
//   sky and outshines grey ice). Why no neutral water here: the least blue cluster is not always
//   ice. In fog, with the pose unrefined, shore land leaks into the ROI's far edge as a small,
//   textured, slightly yellow cluster; a neutral snow cover 4 b units bluer than it was then
//   called water whole (bench/ACCURACY_NOTES.md finding 15).
// - brightness (when colour finds no split): real winter water is rarely blue; dark open water
//   beside a bright sheet is neutral too. The brightest cluster is the ice candidate, with every
//   neutral cluster within min_split_dl / 2 of it; it must be min_split_dl brighter than every
//   water cluster, not bluer than the water (a bright sky reflection is bluer than the dark
//   water beside it), not sparkling (sun glint), and the darker side no brighter than open water
//   gets (haze over one sheet is a brightness ramp, not an edge).
struct SplitTrial {
  bool split = false;
  bool by_brightness = false;
  std::string why;
  double fisher = 0.0;
  int k = 2;
  cv::Mat1f centres;
  std::vector<bool> is_ice;  // per cluster
  double ice_l = 0.0, ice_texture = 0.0;
};

// Mean raw features [L, texture, a, b] per cluster.
using ClusterMeans = std::vector<std::array<double, kDims>>;

ClusterMeans MeansOf(const Features& f, const std::vector<cv::Point>& pts, size_t step,
                     const cv::Mat1i& labels, int k, std::vector<long>* counts) {
  ClusterMeans raw(static_cast<size_t>(k), {0, 0, 0, 0});
  counts->assign(static_cast<size_t>(k), 0);
  for (size_t i = 0, s = 0; i < pts.size(); i += step, ++s) {
    const auto c = static_cast<size_t>(labels(static_cast<int>(s)));
    const cv::Point& p = pts[i];
    raw[c][0] += f.l(p);
    raw[c][1] += f.texture(p);
    raw[c][2] += f.a(p);
    raw[c][3] += f.b(p);
    ++(*counts)[c];
  }
  for (size_t c = 0; c < raw.size(); ++c) {
    for (double& v : raw[c]) v /= static_cast<double>(std::max<long>(1, (*counts)[c]));
  }
  return raw;
}

// Which clusters are ice, by colour or by brightness (see SplitTrial); returns the candidate.
size_t AssignIce(const ClusterMeans& raw, bool by_brightness, const SegmentationOptions& o,
                 std::vector<bool>* is_ice) {
  const int key = by_brightness ? 0 : 3;  // L or b
  size_t ice = 0, darkest = 0;
  for (size_t c = 1; c < raw.size(); ++c) {
    if (raw[c][key] > raw[ice][key]) ice = c;
    if (raw[c][0] < raw[darkest][0]) darkest = c;
  }
  is_ice->assign(raw.size(), false);
  (*is_ice)[ice] = true;
  for (size_t c = 0; c < raw.size(); ++c) {
    if (c == ice) continue;
    if (by_brightness) {
      // Water is the darkest cluster and any within half the contrast of it; the rest is ice
      // (a grey bare sheet beside snow on ice is ice too).
      (*is_ice)[c] = raw[c][0] >= raw[darkest][0] + 0.5 * o.min_split_dl;
    } else {
      (*is_ice)[c] =
          std::abs(raw[c][3]) <= o.ice_max_chroma && std::abs(raw[c][2]) <= o.ice_max_chroma;
    }
  }
  return ice;
}

// Fisher separation of the ice set from the rest along the line between their mean centres.
double SplitFisher(const cv::Mat1f& samples, const cv::Mat1i& labels, const cv::Mat1f& centres,
                   const std::vector<bool>& is_ice, const std::vector<long>& cnt,
                   double* ice_share) {
  cv::Vec<float, kDims> water_centre(0, 0, 0, 0), ice_centre(0, 0, 0, 0), axis;
  long n_ice = 0, n_water = 0;
  for (size_t c = 0; c < is_ice.size(); ++c) {
    cv::Vec<float, kDims>& centre = is_ice[c] ? ice_centre : water_centre;
    for (int d = 0; d < kDims; ++d)
      centre[d] += static_cast<float>(cnt[c]) * centres(static_cast<int>(c), d);
    (is_ice[c] ? n_ice : n_water) += cnt[c];
  }
  if (n_water > 0) water_centre *= 1.f / static_cast<float>(n_water);
  ice_centre *= 1.f / static_cast<float>(std::max<long>(1, n_ice));
  for (int d = 0; d < kDims; ++d) axis[d] = ice_centre[d] - water_centre[d];
  const double len = cv::norm(axis);
  if (len > 1e-6) axis *= static_cast<float>(1.0 / len);
  double sum[2] = {0, 0}, sum2[2] = {0, 0};
  long n[2] = {0, 0};
  for (int i = 0; i < samples.rows; ++i) {
    double pr = 0;
    for (int d = 0; d < kDims; ++d) pr += axis[d] * samples(i, d);
    const int side = is_ice[static_cast<size_t>(labels(i))] ? 1 : 0;
    sum[side] += pr;
    sum2[side] += pr * pr;
    ++n[side];
  }
  double var[2] = {0, 0}, mean[2] = {0, 0};
  for (int s = 0; s < 2; ++s) {
    if (n[s] > 0) {
      mean[s] = sum[s] / n[s];
      var[s] = std::max(0.0, sum2[s] / n[s] - mean[s] * mean[s]);
    }
  }
  *ice_share = static_cast<double>(n[1]) / std::max(1, samples.rows);
  return std::abs(mean[1] - mean[0]) / std::sqrt(0.5 * (var[0] + var[1]) + 1e-6);
}

// Why a brightness split is not one (empty: it is).
std::string BrightnessVeto(const ClusterMeans& raw, const std::vector<bool>& is_ice,
                           const std::vector<long>& cnt, const SegmentationOptions& o) {
  double ice_l = 0.0, water_l = 0.0, water_b = 0.0, water_tex = 0.0;
  long n_water = 0, n_ice = 0;
  for (size_t c = 0; c < raw.size(); ++c) {
    if (is_ice[c]) {
      ice_l += raw[c][0] * static_cast<double>(cnt[c]);
      n_ice += cnt[c];
      continue;
    }
    water_l += raw[c][0] * static_cast<double>(cnt[c]);
    water_b += raw[c][3] * static_cast<double>(cnt[c]);
    water_tex += raw[c][1] * static_cast<double>(cnt[c]);
    n_water += cnt[c];
  }
  ice_l /= static_cast<double>(std::max<long>(1, n_ice));
  water_l /= static_cast<double>(std::max<long>(1, n_water));
  water_b /= static_cast<double>(std::max<long>(1, n_water));
  water_tex /= static_cast<double>(std::max<long>(1, n_water));
  for (size_t c = 0; c < raw.size(); ++c) {
    if (!is_ice[c]) continue;
    if (std::hypot(raw[c][2], raw[c][3]) > o.cues.neutral_max_chroma) return "no neutral cluster";
    if (raw[c][3] < water_b - o.cues.reference_min_spread_ab) return "brighter side bluer: sky";
    if (raw[c][1] > 2.0 * water_tex + 1.0) return "brighter side sparkles: glint";
  }
  if (ice_l - water_l < o.min_split_dl) return "no brightness contrast";
  // Haze over one sheet brightens or dims it with range, not at an edge: a darker side as bright
  // as a neutral sheet (cues.bright_ice_min_l) is no open water.
  if (water_l >= o.cues.bright_ice_min_l) return "darker side too bright for water: haze";
  return "";
}

// One k-means clustering of the samples, with its per-cluster means; read by colour and by
// brightness without clustering twice.
struct Clustering {
  int k = 0;
  cv::Mat1i labels;
  cv::Mat1f centres;
  ClusterMeans raw;
  std::vector<long> counts;
};

Clustering Cluster(const Features& f, const std::vector<cv::Point>& pts, size_t step,
                   const cv::Mat1f& samples, int k, const SegmentationOptions& o) {
  Clustering c;
  c.k = k;
  cv::theRNG().state = o.seed;
  cv::kmeans(samples, k, c.labels,
             cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01),
             o.kmeans_attempts, cv::KMEANS_PP_CENTERS, c.centres);
  c.raw = MeansOf(f, pts, step, c.labels, k, &c.counts);
  return c;
}

SplitTrial TrySplit(const Clustering& cl, const cv::Mat1f& samples, bool by_brightness,
                    const SegmentationOptions& o) {
  SplitTrial t;
  t.k = cl.k;
  t.by_brightness = by_brightness;
  t.centres = cl.centres;
  const cv::Mat1i& best = cl.labels;
  const std::vector<long>& cnt = cl.counts;
  const ClusterMeans& raw = cl.raw;
  const size_t ice = AssignIce(raw, by_brightness, o, &t.is_ice);
  long n_ice_set = 0, n_water = 0;
  double min_db = 1e9;  // over the water clusters; 1e9 when every cluster is ice
  for (size_t c = 0; c < raw.size(); ++c) {
    if (!t.is_ice[c]) {
      n_water += cnt[c];
      min_db = std::min(min_db, raw[ice][3] - raw[c][3]);
      continue;
    }
    t.ice_l += raw[c][0] * static_cast<double>(cnt[c]);
    t.ice_texture += raw[c][1] * static_cast<double>(cnt[c]);
    n_ice_set += cnt[c];
  }
  t.ice_l /= static_cast<double>(std::max<long>(1, n_ice_set));
  t.ice_texture /= static_cast<double>(std::max<long>(1, n_ice_set));
  double ice_frac = 0.0;
  t.fisher = SplitFisher(samples, best, t.centres, t.is_ice, cnt, &ice_frac);
  const bool neutral =
      std::abs(raw[ice][3]) <= o.ice_max_chroma && std::abs(raw[ice][2]) <= o.ice_max_chroma;
  if (n_water == 0) {
    t.why = by_brightness ? "no brightness contrast" : "no colour contrast";
  } else if (std::min(ice_frac, 1.0 - ice_frac) < o.min_cluster_fraction) {
    t.why = "one class (smaller cluster too small)";
  } else if (t.fisher < o.min_split_fisher) {
    t.why = "one class (clusters overlap)";
  } else if (by_brightness) {
    t.why = BrightnessVeto(raw, t.is_ice, cnt, o);
    t.split = t.why.empty();
  } else if (!neutral) {
    t.why = "no neutral cluster";
  } else if (min_db < o.min_split_db) {
    t.why = "no colour contrast";
  } else {
    t.split = true;
  }
  return t;
}

// Two clusters first; when ice is a small share, 2-means splits the water by range instead, so
// three clusters get a second chance at isolating it, and a fourth isolates a thin band of ice
// seen from afar (a few tenths of a percent of the ROI). Colour first, then brightness.
SplitTrial BestSplit(const Features& f, const std::vector<cv::Point>& pts, size_t step,
                     const cv::Mat1f& samples, const SegmentationOptions& o) {
  SplitTrial first;
  std::vector<Clustering> clusterings;
  for (int k = 2; k <= 4; ++k) {
    clusterings.push_back(Cluster(f, pts, step, samples, k, o));
    SplitTrial t = TrySplit(clusterings.back(), samples, false, o);
    if (t.split) return t;
    if (k == 2) first = std::move(t);
  }
  // By brightness, three clusters first: dark water, grey bare ice and snow on ice are three
  // levels, and two clusters put the grey ice with the water.
  for (const int k : {3, 2, 4}) {
    SplitTrial t = TrySplit(clusterings[static_cast<size_t>(k - 2)], samples, true, o);
    if (t.split) return t;
  }
  return first;  // the colour 2-means trial: its reason and separation go to the stats
}

// Robust statistics of the ROI points (every step-th) for which keep(label) holds.
template <typename Keep>
SurfaceStats StatsOf(const Features& f, const std::vector<cv::Point>& pts, size_t step,
                     const cv::Mat1b& lab_w, Keep keep) {
  std::vector<float> l, a, b, t;
  for (size_t i = 0; i < pts.size(); i += step) {
    if (!keep(lab_w(pts[i]))) continue;
    l.push_back(f.l(pts[i]));
    a.push_back(f.a(pts[i]));
    b.push_back(f.b(pts[i]));
    t.push_back(f.texture(pts[i]));
  }
  SurfaceStats s;
  s.pixels = static_cast<long>(l.size() * step);
  if (l.empty()) return s;
  auto quantile = [](std::vector<float>& v, double q) {
    auto it = v.begin() + static_cast<long>(q * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), it, v.end());
    return static_cast<double>(*it);
  };
  const double p10 = quantile(l, 0.1), p90 = quantile(l, 0.9);
  s.l = quantile(l, 0.5);
  s.l_spread = (p90 - p10) / 2.56;
  s.a = quantile(a, 0.5);
  s.b = quantile(b, 0.5);
  s.texture = quantile(t, 0.5);
  return s;
}

// Labels every ROI point by its nearest cluster; sun glint (much brighter than the ice and
// sparkling) goes back to water.
void LabelBySplit(const Features& f, const std::vector<cv::Point>& pts, const SplitTrial& trial,
                  const SegmentationOptions& options, cv::Mat1b lab_w) {
  const float glare_l = static_cast<float>(trial.ice_l + options.glare_l_margin);
  const float glare_t = static_cast<float>(2.0 * trial.ice_texture + 1.0);
  for (const cv::Point& p : pts) {
    float v[kDims];
    FeatureVector(f, options, p.y, p.x, v);
    int nearest = 0;
    double best_d = 1e30;
    for (int c = 0; c < trial.k; ++c) {
      double d2 = 0;
      for (int d = 0; d < kDims; ++d)
        d2 += (v[d] - trial.centres(c, d)) * (v[d] - trial.centres(c, d));
      if (d2 < best_d) {
        best_d = d2;
        nearest = c;
      }
    }
    bool ice = trial.is_ice[static_cast<size_t>(nearest)];
    if (ice && f.l(p) > glare_l && f.texture(p) > glare_t) ice = false;
    lab_w(p) = ice ? kSegIce : kSegWater;
  }
}

// Morphology on the ice layer (inside the ROI only), then small islands of either class.
void CleanSplitMask(const Features& f, const cv::Mat1b& roi_w, long n_roi,
                    const SegmentationOptions& options, const cv::Size& ws, const cv::Rect& win,
                    Scratch& sc, cv::Mat1b lab_w) {
  if (options.morph_radius > 0) {
    const cv::Mat k = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(2 * options.morph_radius + 1, 2 * options.morph_radius + 1));
    cv::Mat1b ice = WindowOf(sc.ice_w_buf, ws, win, CV_8U);
    cv::Mat1b grown = WindowOf(sc.grown_w_buf, ws, win, CV_8U);
    cv::compare(lab_w, kSegIce, ice, cv::CMP_EQ);
    // Isolated constant border with the default morphology value: pixels beyond the window
    // neither grow nor shrink the ice, as beyond the frame.
    const int border = cv::BORDER_CONSTANT | cv::BORDER_ISOLATED;
    cv::morphologyEx(ice, grown, cv::MORPH_OPEN, k, cv::Point(-1, -1), 1, border);
    // The ROI's border (the shore) is not an ice/water boundary: an opening with the land
    // counted as ice keeps ice that is thin only because it meets the shore (a far view sees
    // where an edge meets the shore as a sliver of a few rows). Such rescued ice is kept where
    // it touches ice the plain opening kept and is small (max_shore_rescue_px): not long
    // lines along the shore. For the closing the land counts as water, as before, so a water
    // strip along the shore is not filled.
    if (options.max_shore_rescue_px > 0) {
      RescueShoreIce(ice, roi_w, k, border, options.max_shore_rescue_px, &grown);
    }
    if (options.max_tip_rescue_px > 0) {
      PutBackTouching(ice & roi_w & ~grown, options.max_tip_rescue_px, &grown);
    }
    cv::morphologyEx(grown, ice, cv::MORPH_CLOSE, k, cv::Point(-1, -1), 1, border);
    cv::bitwise_and(ice, roi_w, ice);
    lab_w.setTo(kSegWater, roi_w);
    lab_w.setTo(kSegIce, ice);
  }
  const int min_area = static_cast<int>(options.min_component_fraction * n_roi);
  if (min_area > 1) {
    const cv::Mat1b bin = WindowOf(sc.bin_buf, ws, win, CV_8U);
    const cv::Mat1i cc = WindowOf(sc.cc_buf, ws, win, CV_32S);
    RemoveSmall(lab_w, kSegIce, kSegWater, min_area, bin, cc);
    // Blue water against the shore stays (SegmentationOptions.shore_water_max_b).
    RemoveSmall(lab_w, kSegWater, kSegIce, min_area, bin, cc,
                {&roi_w, &f.b, options.shore_water_max_b});
  }
}

// A brightness split whose bright side is far darker than the bright neutral surfaces around it
// (snow on the shore, the sky) is reflections on water (the sky's and the trees' on calm water),
// not a sheet: without colour contrast the two sides are told apart only by how bright they
// are against the scene's white.
bool BrightSideIsNotSnow(const SurfaceStats& ice_side, const ShoreContext& context,
                         const SegmentationCueOptions& cues) {
  return context.has_bright_neutral && context.bright_l - ice_side.l >= cues.context_water_margin_l;
}

// Share of the water pixels of a split within `rows` pixels of the ROI's border.
double WaterNearBorderShare(const cv::Mat1b& roi_w, const cv::Mat1b& lab_w, double rows) {
  cv::Mat1f dist;
  cv::distanceTransform(roi_w, dist, cv::DIST_L2, 3);
  long near = 0, water = 0;
  for (int r = 0; r < lab_w.rows; ++r) {
    const unsigned char* l = lab_w[r];
    const float* d = dist[r];
    for (int c = 0; c < lab_w.cols; ++c) {
      if (l[c] != kSegWater) continue;
      ++water;
      near += d[c] <= rows ? 1 : 0;
    }
  }
  return water > 0 ? static_cast<double>(near) / static_cast<double>(water) : 0.0;
}

}  // namespace

void SegmentationOptions::Check() const {
  Require(work_width == 0 || work_width >= 64, "work_width", work_width, "must be 0 or >= 64");
  Require(texture_radius >= 1 && texture_radius <= 15, "texture_radius", texture_radius,
          "must be in [1, 15]");
  Require(min_split_db > 0, "min_split_db", min_split_db, "must be > 0");
  Require(ice_max_chroma > 0, "ice_max_chroma", ice_max_chroma, "must be > 0");
  Require(weight_l >= 0 && weight_texture >= 0 && weight_a >= 0 && weight_b > 0, "weight_b",
          weight_b, "feature weights must be >= 0 and weight_b > 0");
  Require(min_split_fisher > 0, "min_split_fisher", min_split_fisher, "must be > 0");
  Require(min_cluster_fraction >= 0 && min_cluster_fraction < 0.5, "min_cluster_fraction",
          min_cluster_fraction, "must be in [0, 0.5)");
  Require(min_split_dl > 0, "min_split_dl", min_split_dl, "must be > 0");
  Require(wet_margin_rows > 0 && wet_margin_rows <= 0.5, "wet_margin_rows", wet_margin_rows,
          "must be in (0, 0.5]");
  Require(wet_margin_share > 0 && wet_margin_share <= 1, "wet_margin_share", wet_margin_share,
          "must be in (0, 1]");
  Require(glare_l_margin > 0, "glare_l_margin", glare_l_margin, "must be > 0");
  Require(morph_radius >= 0 && morph_radius <= 20, "morph_radius", morph_radius,
          "must be in [0, 20]");
  Require(min_component_fraction >= 0 && min_component_fraction < 0.5, "min_component_fraction",
          min_component_fraction, "must be in [0, 0.5)");
  Require(max_shore_rescue_px >= 0, "max_shore_rescue_px", max_shore_rescue_px, "must be >= 0");
  Require(max_tip_rescue_px >= 0, "max_tip_rescue_px", max_tip_rescue_px, "must be >= 0");
  Require(std::isfinite(shore_water_max_b), "shore_water_max_b", shore_water_max_b,
          "must be finite");
  Require(kmeans_attempts >= 1 && kmeans_attempts <= 20, "kmeans_attempts", kmeans_attempts,
          "must be in [1, 20]");
  cues.Check();
}

namespace {

// The frame at the segmentation's work resolution, with its ROI and the window that holds it.
struct WorkFrame {
  double scale = 1.0;
  cv::Mat image;       // work image (the frame itself at scale 1)
  cv::Mat1b roi;       // work-size ROI, 255 inside (sc.roi)
  cv::Mat1b roi_full;  // the caller's ROI (shared, read only), or all-255
  cv::Rect win;
};

WorkFrame PrepareWork(const cv::Mat& frame_bgr, const cv::Mat& roi_in,
                      const SegmentationOptions& options, Scratch& sc) {
  if (frame_bgr.empty() || frame_bgr.type() != CV_8UC3) {
    throw std::invalid_argument("SegmentIce: frame must be a non-empty 8-bit BGR image (CV_8UC3)");
  }
  WorkFrame w;
  if (roi_in.empty()) {
    w.roi_full = cv::Mat1b(frame_bgr.size(), 255);
  } else {
    if (roi_in.size() != frame_bgr.size() || roi_in.type() != CV_8U) {
      throw std::invalid_argument("SegmentIce: ROI mask must be CV_8U of the frame's size (" +
                                  std::to_string(frame_bgr.cols) + "x" +
                                  std::to_string(frame_bgr.rows) + "), got " +
                                  std::to_string(roi_in.cols) + "x" + std::to_string(roi_in.rows));
    }
    w.roi_full = roi_in;  // shared, read only: nonzero = inside
  }
  if (options.work_width > 0 && frame_bgr.cols > options.work_width) {
    w.scale = static_cast<double>(options.work_width) / frame_bgr.cols;
  }
  if (w.scale < 1.0) {
    const cv::Size ws(options.work_width,
                      std::max(1, static_cast<int>(std::lround(frame_bgr.rows * w.scale))));
    cv::resize(frame_bgr, sc.work, ws, 0, 0, cv::INTER_AREA);
    w.image = sc.work;
    cv::resize(w.roi_full, sc.labels, ws, 0, 0, cv::INTER_NEAREST);
    cv::compare(sc.labels, 0, sc.roi, cv::CMP_NE);
  } else {
    w.image = frame_bgr;
    cv::compare(w.roi_full, 0, sc.roi, cv::CMP_NE);
  }
  w.roi = sc.roi;
  // Everything up to the labels runs in a window: the ROI's bounding box (about half of a
  // station's frame) plus a margin that holds the texture window and the morphology's reach, so
  // no value read on an ROI pixel changes. Outside it features are never read and labels stay
  // kSegOutside. Points (pts) are window coordinates.
  w.win = cv::boundingRect(w.roi);
  const cv::Rect frame_rect(0, 0, w.image.cols, w.image.rows);
  if (w.win.area() == 0) {
    w.win = frame_rect;
  } else {
    const int margin = std::max(options.texture_radius, 4 * options.morph_radius) + 2;
    w.win = cv::Rect(w.win.x - margin, w.win.y - margin, w.win.width + 2 * margin,
                     w.win.height + 2 * margin) &
            frame_rect;
  }
  return w;
}

// Back to full resolution: linear interpolation of the ice indicator gives edges smoother than
// the work grid; the ROI is applied at full resolution. decided: false leaves the ROI at 0.
void ToFullResolution(const WorkFrame& w, const cv::Size& frame_size, bool decided, Scratch& sc,
                      SegmentationResult* result) {
  SegmentationStats& st = result->stats;
  if (w.scale < 1.0) {
    // Outside the work ROI the ice layer is extended by a pixel so that full-resolution ROI
    // pixels on the border interpolate between decided values only.
    cv::Mat1b& ice8 = sc.ice8;
    cv::compare(sc.labels, kSegIce, ice8, cv::CMP_EQ);
    cv::dilate(ice8, sc.grown, cv::Mat());
    sc.grown.copyTo(ice8, w.roi == 0);
    // One pass at full resolution (fresh full-size temporaries are costly: page faults).
    // At exactly half resolution the bilinear value at a full-resolution pixel is >= 128 iff
    // its nearest work pixel (weight 9/16 of the four) is ice: the other three weigh 7/16
    // together. So the resize is skipped there and the work pixel read directly.
    const bool half = ice8.cols * 2 == frame_size.width && ice8.rows * 2 == frame_size.height;
    cv::Mat1b& ice_full = sc.ice_full;
    if (!half) cv::resize(ice8, ice_full, frame_size, 0, 0, cv::INTER_LINEAR);
    result->mask = cv::Mat1b(frame_size, static_cast<unsigned char>(kSegOutside));
    // Local counts: the stats' members, written through in the loop, kept it from registers.
    long roi_px = 0, ice_px = 0;
    for (int r = 0; r < result->mask.rows; ++r) {
      const unsigned char* m = w.roi_full[r];
      const unsigned char* ic = half ? ice8[r / 2] : ice_full[r];
      unsigned char* o = result->mask[r];
      for (int c = 0; c < result->mask.cols; ++c) {
        if (!m[c]) continue;
        ++roi_px;
        if (!decided) continue;
        const bool ice = (half ? ic[c / 2] : ic[c]) >= 128;
        o[c] = ice ? kSegIce : kSegWater;
        ice_px += ice ? 1 : 0;
      }
    }
    st.roi_pixels += roi_px;
    if (decided) {
      st.ice_pixels += ice_px;
      st.water_pixels += roi_px - ice_px;
    }
  } else {
    result->mask = sc.labels.clone();  // labels is a per-thread buffer
    st.roi_pixels = cv::countNonZero(w.roi_full);
    st.ice_pixels = cv::countNonZero(result->mask == kSegIce);
    st.water_pixels = cv::countNonZero(result->mask == kSegWater);
  }
}

std::string FixedL(double v, int digits = 1) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

// Whether the water side of the split in lab_w (window coordinates) mirrors the shore above the
// ROI (SegmentationCueOptions.mirror_*): read on the whole work image's L*, so that the rows
// above the ROI's window count.
bool MirrorOfShore(const WorkFrame& w, const cv::Mat1b& lab_w, double dark_above_l,
                   const SegmentationCueOptions& cues) {
  cv::Mat lab;
  cv::cvtColor(w.image, lab, cv::COLOR_BGR2Lab);
  cv::Mat1b l8;
  cv::extractChannel(lab, l8, 0);
  cv::Mat1f l;
  l8.convertTo(l, CV_32F, 100.0 / 255.0);
  cv::Mat1b dark(w.image.size(), static_cast<unsigned char>(0));
  cv::Mat1b(lab_w == kSegWater).copyTo(dark(w.win));
  return MirrorShare(l, w.roi, dark, dark_above_l, cues) >= cues.mirror_min_share;
}

}  // namespace

SegmentationResult SegmentIce(const cv::Mat& frame_bgr, const cv::Mat& roi_in,
                              const SegmentationOptions& options,
                              const AppearanceReference* reference) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  Scratch& sc = ThreadScratch();
  const WorkFrame w = PrepareWork(frame_bgr, roi_in, options, sc);
  const cv::Rect win = w.win;
  const cv::Size ws = w.image.size();
  sc.lab = WindowOf(sc.lab_buf, ws, win, CV_8UC3);
  {
    cv::Mat1f* planes[10] = {&sc.f.l, &sc.f.a, &sc.f.b, &sc.f.texture, &sc.weight,
                             &sc.vw,  &sc.v2w, &sc.sw,  &sc.s1,        &sc.s2};
    for (size_t i = 0; i < 10; ++i) *planes[i] = WindowOf(sc.float_buf[i], ws, win, CV_32F);
  }
  const cv::Mat1b roi_w = w.roi(win);
  const Features& f = ComputeFeatures(w.image(win), roi_w, options.texture_radius, sc);

  SegmentationResult result;
  SegmentationStats& st = result.stats;
  cv::Mat1b& labels = sc.labels;
  labels.create(ws);
  labels.setTo(static_cast<unsigned char>(kSegOutside));
  cv::Mat1b lab_w = labels(win);

  // Samples inside the ROI (a regular subsample keeps k-means cheap and deterministic).
  std::vector<cv::Point>& pts = sc.pts;
  pts.clear();
  for (int r = 0; r < roi_w.rows; ++r) {
    const unsigned char* m = roi_w[r];
    for (int c = 0; c < roi_w.cols; ++c) {
      if (m[c]) pts.emplace_back(c, r);
    }
  }
  const long n_roi = static_cast<long>(pts.size());
  bool decided = n_roi >= 50;
  if (!decided) {
    st.decision = "roi too small";
  } else {
    const size_t step = std::max<size_t>(1, pts.size() / 5000);
    cv::Mat1f samples(static_cast<int>((pts.size() + step - 1) / step), kDims);
    for (size_t i = 0, k = 0; i < pts.size(); i += step, ++k) {
      FeatureVector(f, options, pts[i].y, pts[i].x, samples[static_cast<int>(k)]);
    }
    auto all = [](unsigned char) { return true; };
    st.surface = StatsOf(f, pts, step, lab_w, all);
    const SplitTrial trial = BestSplit(f, pts, step, samples, options);
    st.fisher = trial.fisher;
    bool split = trial.split;
    bool by_brightness = trial.by_brightness;
    std::string veto, how;
    bool mirrored = false;
    const auto is_ice = [](unsigned char k) { return k == kSegIce; };
    const auto is_water = [](unsigned char k) { return k == kSegWater; };
    // The vetoes of a split labelled into lab_w (empty: none).
    const auto veto_of = [&](bool brightness, double dark_above_l) -> std::string {
      const SurfaceStats ice_side = StatsOf(f, pts, step, lab_w, is_ice);
      if (reference != nullptr && reference->frames > 0) {
        const SurfaceStats water_side = StatsOf(f, pts, step, lab_w, is_water);
        // The side nearer the station's open water is the water: only a brighter side that
        // matches it, and better than the darker side does, vetoes the split.
        if (MatchesOpenWater(ice_side, *reference, options.cues) &&
            OpenWaterDistance(ice_side, *reference, options.cues) <
                OpenWaterDistance(water_side, *reference, options.cues)) {
          return "the brighter side matches the station's open water";
        }
      }
      if (!brightness) return "";
      const SurfaceStats dark_side = StatsOf(f, pts, step, lab_w, is_water);
      // A sheet ends at an edge; open water brightening towards grazing is a ramp.
      const double sharpness =
          SplitBoundarySharpness(f.l, roi_w, lab_w == kSegIce, ice_side.l - dark_side.l);
      if (sharpness < options.cues.edge_split_min_sharpness) {
        return "the sides meet in a brightness ramp, not at an edge (sharpness " +
               FixedL(sharpness, 2) + "/px): sky reflection on water";
      }
      if (ice_side.texture > 2.0 * dark_side.texture + 1.0) {
        return "the brighter side sparkles: glint";
      }
      // Haze over one sheet (see BrightnessVeto).
      if (dark_side.l >= options.cues.bright_ice_min_l) {
        return "darker side too bright for water: haze";
      }
      if (st.context.band_pixels == 0) {
        st.context = MeasureShoreContext(w.image, w.roi, st.surface.l, options.cues);
      }
      if (BrightSideIsNotSnow(ice_side, st.context, options.cues)) {
        return "the brighter side is far darker than the shore's bright surfaces";
      }
      if (WaterNearBorderShare(roi_w, lab_w, options.wet_margin_rows * ws.height) >=
          options.wet_margin_share) {
        return "the darker side is a rim along the shore: a wet margin";
      }
      if (MirrorOfShore(w, lab_w, dark_above_l, options.cues)) {
        mirrored = true;
        return "the darker side mirrors the far shore: reflections on calm water";
      }
      return "";
    };
    if (split) {
      LabelBySplit(f, pts, trial, options, lab_w);
      const SurfaceStats ice_side = StatsOf(f, pts, step, lab_w, is_ice);
      const SurfaceStats water_side = StatsOf(f, pts, step, lab_w, is_water);
      veto = veto_of(trial.by_brightness, 0.5 * (ice_side.l + water_side.l));
      split = veto.empty();
      how = std::string("two classes (") + std::to_string(trial.k) + " clusters, " +
            (trial.by_brightness ? "brightness" : "colour") + "): " +
            (trial.by_brightness ? "the brighter side is ice" : "the neutral one is ice");
    }
    if (!split && !mirrored) {
      // No clustering split: brightness at an edge (SegmentationCueOptions.edge_split_*).
      const BrightnessEdgeSplit es =
          FindBrightnessEdgeSplit(f.l, roi_w, options.min_cluster_fraction, options.cues);
      if (es.ok) {
        for (const cv::Point& p : pts) lab_w(p) = es.ice(p) ? kSegIce : kSegWater;
        const SurfaceStats water_side = StatsOf(f, pts, step, lab_w, is_water);
        const std::string v = veto_of(true, water_side.l + 0.5 * es.contrast);
        if (v.empty()) {
          split = true;
          by_brightness = true;
          st.fisher = es.fisher;
          how = std::string("two classes (brightness edge") + (es.detrended ? ", detrended" : "") +
                ", " + FixedL(es.contrast) + " L*, sharpness " + FixedL(es.sharpness, 2) +
                "/px): the brighter side is ice";
        } else if (veto.empty()) {
          veto = v;
        }
      } else if (veto.empty() && !trial.split) {
        veto = trial.why + "; brightness edge: " + es.why;
      }
    }
    if (split) {
      st.split = true;
      st.by_brightness = by_brightness;
      st.decision = how;
      CleanSplitMask(f, roi_w, n_roi, options, ws, win, sc, lab_w);
    } else {
      if (st.context.band_pixels == 0) {
        st.context = MeasureShoreContext(w.image, w.roi, st.surface.l, options.cues);
      }
      SurfaceDecision d = DecideOneClassSurface(st.surface, st.context, reference, options.cues);
      if (mirrored && d.verdict != SurfaceVerdict::kIce) {
        d.verdict = SurfaceVerdict::kWater;
        d.why = "the shore's mirror image: water";
      }
      st.decision = (veto.empty() ? trial.why : veto) + "; " + d.why;
      decided = d.verdict != SurfaceVerdict::kUndecided;
      const unsigned char label = d.verdict == SurfaceVerdict::kIce ? kSegIce : kSegWater;
      const unsigned char fill = decided ? label : static_cast<unsigned char>(kSegOutside);
      for (const cv::Point& p : pts) lab_w(p) = fill;
    }
    st.water = StatsOf(f, pts, step, lab_w, [](unsigned char k) { return k == kSegWater; });
    // Class brightness for the stats.
    double sl[3] = {0, 0, 0};
    long nl[3] = {0, 0, 0};
    for (const cv::Point& p : pts) {
      const unsigned char k = lab_w(p);
      sl[k] += f.l(p);
      ++nl[k];
    }
    st.ice_mean_l = nl[kSegIce] ? sl[kSegIce] / nl[kSegIce] : 0.0;
    st.water_mean_l = nl[kSegWater] ? sl[kSegWater] / nl[kSegWater] : 0.0;
  }
  ToFullResolution(w, frame_bgr.size(), decided, sc, &result);
  st.undecided_pixels = st.roi_pixels - st.ice_pixels - st.water_pixels;
  const long decided_px = st.ice_pixels + st.water_pixels;
  st.ice_fraction = decided_px > 0 ? static_cast<double>(st.ice_pixels) / decided_px : 0.0;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

double MaskAgreement(const cv::Mat1b& a, const cv::Mat1b& b) {
  if (a.size() != b.size()) throw std::invalid_argument("MaskAgreement: masks differ in size");
  long both = 0, same = 0;
  for (int r = 0; r < a.rows; ++r) {
    for (int c = 0; c < a.cols; ++c) {
      if (a(r, c) && b(r, c)) {
        ++both;
        same += a(r, c) == b(r, c);
      }
    }
  }
  return both > 0 ? static_cast<double>(same) / both : 0.0;
}

double LabelIoU(const cv::Mat1b& a, const cv::Mat1b& b, unsigned char label_a,
                unsigned char label_b, const cv::Mat& valid) {
  if (a.size() != b.size() || (!valid.empty() && valid.size() != a.size())) {
    throw std::invalid_argument("LabelIoU: masks differ in size");
  }
  long inter = 0, uni = 0;
  for (int r = 0; r < a.rows; ++r) {
    const unsigned char* v = valid.empty() ? nullptr : valid.ptr<unsigned char>(r);
    for (int c = 0; c < a.cols; ++c) {
      if (v && !v[c]) continue;
      const bool x = a(r, c) == label_a, y = b(r, c) == label_b;
      inter += x && y;
      uni += x || y;
    }
  }
  return uni > 0 ? static_cast<double>(inter) / uni : 1.0;
}

}  // namespace icewatch::measure
