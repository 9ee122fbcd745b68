// JPEG encoding for the HTTP snapshot and the ISAPI picture.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace icewatch::camsim {

std::string EncodeJpeg(const cv::Mat& bgr, int quality);

}  // namespace icewatch::camsim
