// JPEG encoding for the HTTP snapshot and the ISAPI picture.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace icewatch::camsim {

std::string EncodeJpeg(const cv::Mat& bgr, int quality);

}  // namespace icewatch::camsim
