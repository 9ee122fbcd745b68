#include "drivers/snapshot/snapshot_frame_source.h"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <thread>

#include "drivers/vendor_http.h"

namespace icewatch::drivers {

void SnapshotOptions::Check() const {
  if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0) {
    throw std::invalid_argument("snapshot url '" + RedactUrl(url) + "' must be http(s)://");
  }
  if (interval.count() <= 0) throw std::invalid_argument("snapshot interval must be > 0 ms");
  http.Check();
  watch.Check();
}

cv::Mat FetchSnapshot(http::HttpClient& client, const std::string& url) {
  http::HttpRequest request;
  request.url = url;
  const std::string body = VendorRequest(client, request, "GetSnapshot");
  const std::vector<unsigned char> bytes(body.begin(), body.end());
  cv::Mat image = bytes.empty() ? cv::Mat() : cv::imdecode(bytes, cv::IMREAD_COLOR);
  if (image.empty()) {
    throw DriverError(ErrorKind::kMalformedReply, client.camera_id(), "GetSnapshot",
                      RedactUrl(url) + ": reply of " + std::to_string(body.size()) +
                          " bytes is not a decodable image");
  }
  return image;
}

SnapshotFrameSource::SnapshotFrameSource(std::string camera_id, SnapshotOptions options)
    : ThreadedFrameSource(camera_id, RedactUrl(options.url), options.watch),
      options_(std::move(options)),
      http_(camera_id, options_.http) {
  options_.Check();
}

SnapshotFrameSource::~SnapshotFrameSource() { Stop(); }

bool SnapshotFrameSource::Read(cv::Mat* bgr) {
  const auto now = std::chrono::steady_clock::now();
  if (next_ > now)
    InterruptibleSleep(std::chrono::duration_cast<std::chrono::milliseconds>(next_ - now));
  if (stopping()) return false;
  next_ = std::chrono::steady_clock::now() + options_.interval;
  *bgr = FetchSnapshot(http_, options_.url);  // throws on failure -> backoff and retry
  return true;
}

}  // namespace icewatch::drivers
