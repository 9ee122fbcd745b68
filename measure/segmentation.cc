#include "measure/segmentation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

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

// Masked local mean and std: land outside the ROI must not leak texture into the border.
void MaskedLocalStd(const cv::Mat1f& value, const cv::Mat1f& weight, int radius, cv::Mat1f& std_out) {
  const cv::Size k(2 * radius + 1, 2 * radius + 1);
  cv::Mat1f vw = value.mul(weight), v2w = value.mul(value).mul(weight);
  cv::Mat1f sw, s1, s2;
  cv::boxFilter(weight, sw, CV_32F, k, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::boxFilter(vw, s1, CV_32F, k, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::boxFilter(v2w, s2, CV_32F, k, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  std_out.create(value.size());
  for (int r = 0; r < value.rows; ++r) {
    const float* w = sw[r];
    const float* m1 = s1[r];
    const float* m2 = s2[r];
    float* o = std_out[r];
    for (int c = 0; c < value.cols; ++c) {
      if (w[c] < 1e-3f) {
        o[c] = 0.f;
        continue;
      }
      const float mean = m1[c] / w[c];
      o[c] = std::sqrt(std::max(0.f, m2[c] / w[c] - mean * mean));
    }
  }
}

Features ComputeFeatures(const cv::Mat& bgr, const cv::Mat1b& roi, int radius) {
  cv::Mat lab;
  bgr.convertTo(lab, CV_32FC3, 1.0 / 255.0);
  cv::cvtColor(lab, lab, cv::COLOR_BGR2Lab);
  std::vector<cv::Mat1f> ch(3);
  cv::split(lab, ch);
  Features f;
  f.l = ch[0];
  f.a = ch[1];
  f.b = ch[2];
  cv::Mat1f weight;
  roi.convertTo(weight, CV_32F, 1.0 / 255.0);
  MaskedLocalStd(f.l, weight, radius, f.texture);
  return f;
}

// Feature vector of one pixel. Texture is compressed (sqrt-like) so glints do not dominate;
// chroma is down-weighted: ice and water are both nearly grey, colour is a weak cue.
constexpr int kDims = 4;
inline void FeatureVector(const Features& f, int r, int c, float* out) {
  out[0] = f.l(r, c);
  out[1] = 4.f * std::sqrt(f.texture(r, c));
  out[2] = 0.7f * f.a(r, c);
  out[3] = 0.7f * f.b(r, c);
}

double Median(std::vector<float> v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Removes connected components of `label` smaller than min_area by giving them `other`.
void RemoveSmall(cv::Mat1b& labels, unsigned char label, unsigned char other, int min_area) {
  cv::Mat1b bin = labels == label;
  cv::Mat1i cc;
  cv::Mat stats, centroids;
  const int n = cv::connectedComponentsWithStats(bin, cc, stats, centroids, 8, CV_32S);
  std::vector<bool> small(static_cast<size_t>(n), false);
  for (int i = 1; i < n; ++i) small[static_cast<size_t>(i)] = stats.at<int>(i, cv::CC_STAT_AREA) < min_area;
  for (int r = 0; r < labels.rows; ++r) {
    const int* p = cc[r];
    unsigned char* o = labels[r];
    for (int c = 0; c < labels.cols; ++c) {
      if (p[c] > 0 && small[static_cast<size_t>(p[c])]) o[c] = other;
    }
  }
}

}  // namespace

void SegmentationOptions::Check() const {
  Require(work_width == 0 || work_width >= 64, "work_width", work_width, "must be 0 or >= 64");
  Require(texture_radius >= 1 && texture_radius <= 15, "texture_radius", texture_radius,
          "must be in [1, 15]");
  Require(min_split_contrast_l > 0, "min_split_contrast_l", min_split_contrast_l, "must be > 0");
  Require(min_split_fisher > 0, "min_split_fisher", min_split_fisher, "must be > 0");
  Require(min_cluster_fraction >= 0 && min_cluster_fraction < 0.5, "min_cluster_fraction",
          min_cluster_fraction, "must be in [0, 0.5)");
  Require(single_class_ice_min_l > 0 && single_class_ice_min_l <= 100, "single_class_ice_min_l",
          single_class_ice_min_l, "must be in (0, 100]");
  Require(glare_l_margin > 0, "glare_l_margin", glare_l_margin, "must be > 0");
  Require(morph_radius >= 0 && morph_radius <= 20, "morph_radius", morph_radius,
          "must be in [0, 20]");
  Require(min_component_fraction >= 0 && min_component_fraction < 0.5, "min_component_fraction",
          min_component_fraction, "must be in [0, 0.5)");
  Require(kmeans_attempts >= 1 && kmeans_attempts <= 20, "kmeans_attempts", kmeans_attempts,
          "must be in [1, 20]");
}

SegmentationResult SegmentIce(const cv::Mat& frame_bgr, const cv::Mat& roi_in,
                              const SegmentationOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  if (frame_bgr.empty() || frame_bgr.type() != CV_8UC3) {
    throw std::invalid_argument("SegmentIce: frame must be a non-empty 8-bit BGR image (CV_8UC3)");
  }
  cv::Mat1b roi_full;
  if (roi_in.empty()) {
    roi_full = cv::Mat1b(frame_bgr.size(), 255);
  } else {
    if (roi_in.size() != frame_bgr.size() || roi_in.type() != CV_8U) {
      throw std::invalid_argument("SegmentIce: ROI mask must be CV_8U of the frame's size (" +
                                  std::to_string(frame_bgr.cols) + "x" +
                                  std::to_string(frame_bgr.rows) + "), got " +
                                  std::to_string(roi_in.cols) + "x" + std::to_string(roi_in.rows));
    }
    roi_full = roi_in != 0;
  }

  // Work resolution.
  double scale = 1.0;
  if (options.work_width > 0 && frame_bgr.cols > options.work_width) {
    scale = static_cast<double>(options.work_width) / frame_bgr.cols;
  }
  cv::Mat work;
  cv::Mat1b roi;
  if (scale < 1.0) {
    const cv::Size ws(options.work_width,
                      std::max(1, static_cast<int>(std::lround(frame_bgr.rows * scale))));
    cv::resize(frame_bgr, work, ws, 0, 0, cv::INTER_AREA);
    cv::resize(roi_full, roi, ws, 0, 0, cv::INTER_NEAREST);
  } else {
    work = frame_bgr;
    roi = roi_full.clone();
  }
  const Features f = ComputeFeatures(work, roi, options.texture_radius);

  SegmentationResult result;
  SegmentationStats& st = result.stats;
  cv::Mat1b labels(work.size(), static_cast<unsigned char>(kSegOutside));

  // Samples inside the ROI (a regular subsample keeps k-means cheap and deterministic).
  std::vector<cv::Point> pts;
  for (int r = 0; r < roi.rows; ++r) {
    const unsigned char* m = roi[r];
    for (int c = 0; c < roi.cols; ++c) {
      if (m[c]) pts.emplace_back(c, r);
    }
  }
  const long n_roi = static_cast<long>(pts.size());
  if (n_roi < 50) {
    st.decision = "roi too small";
  } else {
    const size_t step = std::max<size_t>(1, pts.size() / 5000);
    cv::Mat1f samples(static_cast<int>((pts.size() + step - 1) / step), kDims);
    for (size_t i = 0, k = 0; i < pts.size(); i += step, ++k) {
      FeatureVector(f, pts[i].y, pts[i].x, samples[static_cast<int>(k)]);
    }
    cv::Mat1i best;
    cv::Mat1f centres;
    cv::theRNG().state = options.seed;
    cv::kmeans(samples, 2, best,
               cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01),
               options.kmeans_attempts, cv::KMEANS_PP_CENTERS, centres);
    // Order so that cluster 1 is the brighter one.
    int bright = centres(1, 0) >= centres(0, 0) ? 1 : 0;
    cv::Vec<float, kDims> c_dark, c_bright;
    for (int d = 0; d < kDims; ++d) {
      c_dark[d] = centres(1 - bright, d);
      c_bright[d] = centres(bright, d);
    }
    cv::Vec<float, kDims> axis = c_bright - c_dark;
    const double dist = cv::norm(axis);
    if (dist > 1e-6) axis *= static_cast<float>(1.0 / dist);
    // Fisher separation along the axis through the two centres.
    double sum[2] = {0, 0}, sum2[2] = {0, 0};
    long cnt[2] = {0, 0};
    for (int i = 0; i < samples.rows; ++i) {
      const int k = best(i) == bright ? 1 : 0;
      double p = 0;
      for (int d = 0; d < kDims; ++d) p += axis[d] * samples(i, d);
      sum[k] += p;
      sum2[k] += p * p;
      ++cnt[k];
    }
    double var[2] = {0, 0}, mean[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
      if (cnt[k] > 0) {
        mean[k] = sum[k] / cnt[k];
        var[k] = std::max(0.0, sum2[k] / cnt[k] - mean[k] * mean[k]);
      }
    }
    st.fisher = std::abs(mean[1] - mean[0]) / std::sqrt(0.5 * (var[0] + var[1]) + 1e-6);
    const double small_frac =
        static_cast<double>(std::min(cnt[0], cnt[1])) / std::max<long>(1, samples.rows);
    const double dl = c_bright[0] - c_dark[0];
    const bool split = small_frac >= options.min_cluster_fraction &&
                       st.fisher >= options.min_split_fisher &&
                       dist >= options.min_split_contrast_l;
    // Both clusters bright: two kinds of ice (snow patches on grey ice); both dark: water with
    // reflections. Only a bright cluster over a clearly darker one is an ice/water split.
    std::vector<float> all_l;
    all_l.reserve(static_cast<size_t>(samples.rows));
    for (int i = 0; i < samples.rows; ++i) all_l.push_back(samples(i, 0));
    const double median_l = Median(all_l);
    if (split && c_dark[0] < options.single_class_ice_min_l &&
        c_bright[0] >= options.single_class_ice_min_l - options.min_split_contrast_l) {
      st.split = true;
      st.decision = "two classes: bright cluster is ice";
      const float thr = static_cast<float>(0.5 * (mean[0] + mean[1]));
      const float glare_l = static_cast<float>(c_dark[0] + options.glare_l_margin);
      for (const cv::Point& p : pts) {
        float v[kDims];
        FeatureVector(f, p.y, p.x, v);
        double proj = 0;
        for (int d = 0; d < kDims; ++d) proj += axis[d] * v[d];
        bool ice = proj > thr;
        // Sun glint: far brighter than the ice cluster and strongly textured (sparkle).
        if (ice && v[0] > std::max(glare_l, c_bright[0] + 15.f) && v[1] > 2.f * c_bright[1]) {
          ice = false;
        }
        labels(p) = ice ? kSegIce : kSegWater;
      }
    } else {
      const bool ice = median_l >= options.single_class_ice_min_l;
      st.decision = std::string(split ? "clusters on one side" : "one class") +
                    (ice ? ": bright, ice" : ": water");
      for (const cv::Point& p : pts) labels(p) = ice ? kSegIce : kSegWater;
    }
    (void)dl;

    // Morphology on the ice layer (inside the ROI only), then small islands of either class.
    if (options.morph_radius > 0 && st.split) {
      const cv::Mat k = cv::getStructuringElement(
          cv::MORPH_ELLIPSE, cv::Size(2 * options.morph_radius + 1, 2 * options.morph_radius + 1));
      cv::Mat1b ice = labels == kSegIce;
      cv::morphologyEx(ice, ice, cv::MORPH_OPEN, k);
      cv::morphologyEx(ice, ice, cv::MORPH_CLOSE, k);
      labels.setTo(kSegWater, roi);
      labels.setTo(kSegIce, ice & roi);
    }
    const int min_area = static_cast<int>(options.min_component_fraction * n_roi);
    if (min_area > 1 && st.split) {
      RemoveSmall(labels, kSegIce, kSegWater, min_area);
      RemoveSmall(labels, kSegWater, kSegIce, min_area);
    }
    // Class brightness for the stats.
    double sl[3] = {0, 0, 0};
    long nl[3] = {0, 0, 0};
    for (const cv::Point& p : pts) {
      const unsigned char k = labels(p);
      sl[k] += f.l(p);
      ++nl[k];
    }
    st.ice_mean_l = nl[kSegIce] ? sl[kSegIce] / nl[kSegIce] : 0.0;
    st.water_mean_l = nl[kSegWater] ? sl[kSegWater] / nl[kSegWater] : 0.0;
  }

  // Back to full resolution: linear interpolation of the ice indicator gives edges smoother
  // than the work grid; the ROI is applied at full resolution.
  if (scale < 1.0) {
    cv::Mat1f ice_f, valid_f;
    cv::Mat1b ice8 = labels == kSegIce, valid8 = labels != kSegOutside;
    ice8.convertTo(ice_f, CV_32F, 1.0 / 255.0);
    valid8.convertTo(valid_f, CV_32F, 1.0 / 255.0);
    cv::resize(ice_f, ice_f, frame_bgr.size(), 0, 0, cv::INTER_LINEAR);
    cv::resize(valid_f, valid_f, frame_bgr.size(), 0, 0, cv::INTER_LINEAR);
    result.mask = cv::Mat1b(frame_bgr.size(), static_cast<unsigned char>(kSegOutside));
    for (int r = 0; r < result.mask.rows; ++r) {
      const unsigned char* m = roi_full[r];
      const float* pi = ice_f[r];
      const float* pv = valid_f[r];
      unsigned char* o = result.mask[r];
      for (int c = 0; c < result.mask.cols; ++c) {
        if (!m[c]) continue;
        if (pv[c] < 0.01f) {
          // ROI pixel lost in the downscale: take the class of the nearest work value.
          o[c] = kSegOutside;
          continue;
        }
        o[c] = pi[c] >= 0.5f * pv[c] ? kSegIce : kSegWater;
      }
    }
  } else {
    result.mask = labels;
  }
  st.roi_pixels = cv::countNonZero(roi_full);
  st.ice_pixels = cv::countNonZero(result.mask == kSegIce);
  st.water_pixels = cv::countNonZero(result.mask == kSegWater);
  st.undecided_pixels = st.roi_pixels - st.ice_pixels - st.water_pixels;
  const long decided = st.ice_pixels + st.water_pixels;
  st.ice_fraction = decided > 0 ? static_cast<double>(st.ice_pixels) / decided : 0.0;
  st.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
