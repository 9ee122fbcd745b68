#include "measure/seg_model.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

namespace icewatch::measure {

namespace {

// Multiple of the network's input size (three 2x2 poolings).
constexpr int kSizeMultiple = 8;

template <typename T>
void Require(bool ok, const char* field, T value, const char* what) {
  if (ok) return;
  std::ostringstream s;
  s << "SegModelOptions." << field << " = " << value << ": " << what;
  throw std::invalid_argument(s.str());
}

// The 1x4xHxW input blob of the network contract (seg_model.h) from a work-size frame and ROI,
// padded on the right and bottom to multiples of kSizeMultiple (image mirrored, ROI 0).
cv::Mat MakeInput(const cv::Mat& bgr, const cv::Mat1b& roi) {
  const int h = (bgr.rows + kSizeMultiple - 1) / kSizeMultiple * kSizeMultiple;
  const int w = (bgr.cols + kSizeMultiple - 1) / kSizeMultiple * kSizeMultiple;
  cv::Mat img, r;
  cv::copyMakeBorder(bgr, img, 0, h - bgr.rows, 0, w - bgr.cols, cv::BORDER_REFLECT);
  cv::copyMakeBorder(roi, r, 0, h - roi.rows, 0, w - roi.cols, cv::BORDER_CONSTANT, 0);
  const int dims[] = {1, 4, h, w};
  cv::Mat blob(4, dims, CV_32F);
  std::vector<cv::Mat> planes;
  cv::split(img, planes);
  for (int c = 0; c < 3; ++c) {
    cv::Mat dst(h, w, CV_32F, blob.ptr<float>(0, c));
    planes[static_cast<size_t>(c)].convertTo(dst, CV_32F, 1.0 / (255.0 * 0.25), -0.5 / 0.25);
  }
  cv::Mat roi_plane(h, w, CV_32F, blob.ptr<float>(0, 3));
  cv::Mat1b(r != 0).convertTo(roi_plane, CV_32F, 1.0 / 255.0);
  return blob;
}

// Runs the net on a blob; returns the HxW logit plane (a copy) or throws naming the shape.
cv::Mat1f Forward(cv::dnn::Net& net, const cv::Mat& blob, const char* who) {
  net.setInput(blob);
  const cv::Mat out = net.forward();
  const int h = blob.size[2], w = blob.size[3];
  if (out.dims != 4 || out.size[0] != 1 || out.size[1] != 1 || out.size[2] != h ||
      out.size[3] != w || out.type() != CV_32F) {
    std::ostringstream s;
    s << who << ": the network's output is not 1x1x" << h << "x" << w << " float (dims " << out.dims
      << ")";
    throw std::runtime_error(s.str());
  }
  return cv::Mat1f(h, w, const_cast<float*>(out.ptr<float>())).clone();
}

}  // namespace

void SegModelOptions::Check() const {
  Require(work_width == 0 || work_width >= 32, "work_width", work_width, "must be 0 or >= 32");
  Require(water_max_prob >= 0 && water_max_prob <= ice_min_prob && ice_min_prob <= 1,
          "ice_min_prob", ice_min_prob,
          "needs 0 <= water_max_prob <= ice_min_prob <= 1 (see water_max_prob)");
}

SegmentationResult RunSegModel(const cv::dnn::Net& net_in, const cv::Mat& frame_bgr,
                               const cv::Mat& roi_in, const SegModelOptions& options) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  if (frame_bgr.empty() || frame_bgr.type() != CV_8UC3) {
    throw std::invalid_argument("RunSegModel: frame must be a non-empty 8-bit BGR image (CV_8UC3)");
  }
  if (net_in.empty()) throw std::invalid_argument("RunSegModel: the network is empty (not loaded)");
  cv::Mat1b roi_full;
  if (roi_in.empty()) {
    roi_full = cv::Mat1b(frame_bgr.size(), 255);
  } else {
    if (roi_in.size() != frame_bgr.size() || roi_in.type() != CV_8U) {
      throw std::invalid_argument("RunSegModel: ROI mask must be CV_8U of the frame's size (" +
                                  std::to_string(frame_bgr.cols) + "x" +
                                  std::to_string(frame_bgr.rows) + "), got " +
                                  std::to_string(roi_in.cols) + "x" + std::to_string(roi_in.rows));
    }
    roi_full = roi_in != 0;
  }

  // Work size: at most work_width wide, never enlarged.
  cv::Mat work = frame_bgr;
  cv::Mat1b roi_work = roi_full;
  if (options.work_width > 0 && frame_bgr.cols > options.work_width) {
    const double s = static_cast<double>(options.work_width) / frame_bgr.cols;
    const cv::Size size(options.work_width,
                        std::max(1, static_cast<int>(std::lround(frame_bgr.rows * s))));
    cv::resize(frame_bgr, work, size, 0, 0, cv::INTER_AREA);
    cv::Mat1f roi_f;
    roi_full.convertTo(roi_f, CV_32F, 1.0 / 255.0);
    cv::resize(roi_f, roi_f, size, 0, 0, cv::INTER_AREA);
    roi_work = roi_f > 0.5f;
  }
  cv::dnn::Net net = net_in;  // a handle on the same network
  cv::Mat1f logit =
      Forward(net, MakeInput(work, roi_work), "RunSegModel")(cv::Rect(0, 0, work.cols, work.rows));
  if (work.size() != frame_bgr.size()) {
    cv::resize(logit, logit, frame_bgr.size(), 0, 0, cv::INTER_LINEAR);
  }

  // Thresholds on the logit: p >= q  <=>  logit >= log(q / (1 - q)).
  auto logit_of = [](double p) {
    if (p <= 0) return -HUGE_VAL;
    if (p >= 1) return HUGE_VAL;
    return std::log(p / (1 - p));
  };
  const float ice_min = static_cast<float>(logit_of(options.ice_min_prob));
  const float water_max = static_cast<float>(logit_of(options.water_max_prob));
  SegmentationResult res;
  res.mask = cv::Mat1b(frame_bgr.size(), kSegOutside);
  cv::Mat lab;
  cv::cvtColor(frame_bgr, lab, cv::COLOR_BGR2Lab);
  SegmentationStats& st = res.stats;
  double sum_l[3] = {0, 0, 0}, sum_z[3] = {0, 0, 0}, sum_zz[3] = {0, 0, 0};
  for (int r = 0; r < frame_bgr.rows; ++r) {
    const unsigned char* in = roi_full.ptr<unsigned char>(r);
    const float* z = logit.ptr<float>(r);
    const cv::Vec3b* lp = lab.ptr<cv::Vec3b>(r);
    unsigned char* m = res.mask.ptr<unsigned char>(r);
    for (int c = 0; c < frame_bgr.cols; ++c) {
      if (!in[c]) continue;
      ++st.roi_pixels;
      unsigned char k = kSegOutside;
      if (z[c] >= ice_min) {
        k = kSegIce;
      } else if (z[c] <= water_max) {
        k = kSegWater;
      }
      m[c] = k;
      sum_l[k] += lp[c][0] * (100.0 / 255.0);
      sum_z[k] += z[c];
      sum_zz[k] += static_cast<double>(z[c]) * z[c];
    }
  }
  st.ice_pixels = cv::countNonZero(res.mask == kSegIce);
  st.water_pixels = cv::countNonZero(res.mask == kSegWater);
  st.undecided_pixels = st.roi_pixels - st.ice_pixels - st.water_pixels;
  const long decided = st.ice_pixels + st.water_pixels;
  st.ice_fraction = decided > 0 ? static_cast<double>(st.ice_pixels) / decided : 0.0;
  st.split = st.ice_pixels > 0 && st.water_pixels > 0;
  st.decision = "model";
  st.ice_mean_l = st.ice_pixels ? sum_l[kSegIce] / st.ice_pixels : 0.0;
  st.water_mean_l = st.water_pixels ? sum_l[kSegWater] / st.water_pixels : 0.0;
  if (st.split) {
    const auto n_i = static_cast<double>(st.ice_pixels), n_w = static_cast<double>(st.water_pixels);
    const double m_i = sum_z[kSegIce] / n_i, m_w = sum_z[kSegWater] / n_w;
    const double var =
        (sum_zz[kSegIce] - n_i * m_i * m_i + sum_zz[kSegWater] - n_w * m_w * m_w) / (n_i + n_w);
    st.fisher = (m_i - m_w) / std::sqrt(std::max(var, 1e-12));
  }
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

cv::dnn::Net SegModelFromOnnx(const std::vector<unsigned char>& onnx_bytes,
                              const std::string& source) {
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(onnx_bytes);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(source + ": not a model OpenCV can import (" + e.msg + ")");
  }
  if (net.empty()) throw std::runtime_error(source + ": OpenCV imported an empty network");
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  // The contract: 4 input planes in, one logit plane of the same size out.
  const int dims[] = {1, 4, 16, 16};
  const cv::Mat probe(4, dims, CV_32F, cv::Scalar(0));
  try {
    Forward(net, probe, source.c_str());
  } catch (const cv::Exception& e) {
    throw std::runtime_error(source + ": the network does not take a 1x4x16x16 input (" + e.msg +
                             ")");
  }
  return net;
}

cv::dnn::Net LoadSegModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("segmentation model " + path + ": cannot open the file");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  if (in.bad() || bytes.empty()) {
    throw std::runtime_error("segmentation model " + path + ": cannot read the file (empty?)");
  }
  return SegModelFromOnnx(bytes, "segmentation model " + path);
}

}  // namespace icewatch::measure
