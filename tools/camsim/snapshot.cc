#include "tools/camsim/snapshot.h"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <vector>

namespace icewatch::camsim {

std::string EncodeJpeg(const cv::Mat& bgr, int quality) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw std::runtime_error("JPEG encoding failed");
  }
  return std::string(buf.begin(), buf.end());
}

}  // namespace icewatch::camsim
