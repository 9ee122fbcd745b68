// The learned ice / water segmentation (issue 18): a small fully convolutional network, trained by
// tools/segnet/train.py on rendered and real frames and committed as models/ice_seg_small.onnx,
// run through cv::dnn. It returns the same SegmentationResult and mask codes as SegmentIce
// (measure/segmentation.h), which stays the fallback when no model is configured.
//
// Network contract (models/README.md): input 1x4xHxW float32, H and W multiples of 8, planes
// B, G, R as (value / 255 - 0.5) / 0.25 and the ROI (1 inside, 0 outside); output 1x1xHxW, the
// logit of "ice" per pixel.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <string>
#include <vector>

#include "measure/segmentation.h"

namespace icewatch::measure {

struct SegModelOptions {
  // The frame is scaled so that its width is at most this before the network runs (the width the
  // model was trained at, models/README.md); the mask comes back at full resolution. Pixels.
  // 0 keeps the full resolution. Frames narrower than this are not enlarged.
  int work_width = 480;
  // A pixel inside the ROI is ice when the network's ice probability is at least ice_min_prob,
  // water when it is at most water_max_prob, and undecided (kSegOutside in the mask, counted in
  // stats.undecided_pixels) in between. Probabilities, 0 <= water_max_prob <= ice_min_prob <= 1.
  // 0.65 / 0.35 are not tuned: a band symmetric about 0.5 where the network is unsure.
  double ice_min_prob = 0.65;
  double water_max_prob = 0.35;

  // Throws std::invalid_argument naming the field and value.
  void Check() const;
};

// Runs the network on one frame. frame_bgr: CV_8UC3. roi: CV_8U, same size, nonzero = reservoir
// surface (empty Mat: the whole frame). stats.decision is "model"; stats.split is true when both
// classes are present; fisher is the separation of the two classes' mean ice logits (0 if one
// class). Throws std::invalid_argument on mismatched or empty inputs and std::runtime_error when
// the network's output is not 1x1xHxW. The Net is shared state: do not run one Net from two
// threads at once (copies of a cv::dnn::Net share it too).
SegmentationResult RunSegModel(const cv::dnn::Net& net, const cv::Mat& frame_bgr,
                               const cv::Mat& roi, const SegModelOptions& options = {});

// Builds the network from the bytes of an ONNX file; source names it in errors. Throws
// std::runtime_error naming source when OpenCV cannot import it or it does not map a
// 1x4x16x16 input to a 1x1x16x16 output.
cv::dnn::Net SegModelFromOnnx(const std::vector<unsigned char>& onnx_bytes,
                              const std::string& source);

// I/O, the one exception to measure/'s "no I/O" rule (DESIGN.md section 5), kept to this
// function so that the CLI and the daemon load a model the same way: reads the file at path and
// calls SegModelFromOnnx. Throws std::runtime_error naming the path when it cannot be read or
// is not a usable model.
cv::dnn::Net LoadSegModel(const std::string& path);

}  // namespace icewatch::measure
