#include "drivers/rtsp/rtsp_frame_source.h"

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

namespace icewatch::drivers {

namespace {
void UseTcpTransportOnce() {
  // OpenCV reads this when a capture opens; an operator's own setting wins. A short probe keeps
  // (re)connects fast: FFmpeg's default analysis of a low-rate stream can eat the open timeout.
  static std::once_flag once;
  std::call_once(once, [] {
    setenv("OPENCV_FFMPEG_CAPTURE_OPTIONS",
           "rtsp_transport;tcp|analyzeduration;1000000|probesize;500000", 0);
  });
}

std::string Encode(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof(buf), "%%%02X", c);
      out += buf;
    }
  }
  return out;
}
}  // namespace

void RtspOptions::Check() const {
  if (url.rfind("rtsp://", 0) != 0 && url.rfind("rtsps://", 0) != 0) {
    throw std::invalid_argument("RTSP url '" + RedactUrl(url) + "' must start with rtsp://");
  }
  if (open_timeout.count() <= 0 || read_timeout.count() <= 0) {
    throw std::invalid_argument("RTSP open_timeout and read_timeout must be > 0 ms");
  }
  watch.Check();
}

std::string WithCredentials(const std::string& url, const std::string& user,
                            const std::string& password) {
  const auto scheme = url.find("://");
  if (user.empty() || scheme == std::string::npos) return url;
  const auto slash = url.find('/', scheme + 3);
  const auto at = url.find('@', scheme + 3);
  if (at != std::string::npos && (slash == std::string::npos || at < slash)) return url;
  return url.substr(0, scheme + 3) + Encode(user) + ":" + Encode(password) + "@" +
         url.substr(scheme + 3);
}

RtspFrameSource::RtspFrameSource(std::string camera_id, RtspOptions options)
    : ThreadedFrameSource(std::move(camera_id), RedactUrl(options.url), options.watch),
      options_(std::move(options)) {
  options_.Check();
  UseTcpTransportOnce();
}

RtspFrameSource::~RtspFrameSource() { Stop(); }

void RtspFrameSource::Open() {
  capture_ = std::make_unique<cv::VideoCapture>();
  const std::vector<int> params = {
      cv::CAP_PROP_OPEN_TIMEOUT_MSEC, static_cast<int>(options_.open_timeout.count()),
      cv::CAP_PROP_READ_TIMEOUT_MSEC, static_cast<int>(options_.read_timeout.count())};
  if (!capture_->open(options_.url, cv::CAP_FFMPEG, params) || !capture_->isOpened()) {
    capture_.reset();
    throw std::runtime_error("cannot open " + RedactUrl(options_.url) + " within " +
                             std::to_string(options_.open_timeout.count()) + " ms");
  }
}

bool RtspFrameSource::Read(cv::Mat* bgr) {
  if (!capture_) return false;
  return capture_->read(*bgr) && !bgr->empty();
}

void RtspFrameSource::Close() {
  if (capture_) capture_->release();
  capture_.reset();
}

}  // namespace icewatch::drivers
