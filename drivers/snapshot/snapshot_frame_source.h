// HTTP JPEG snapshots (ONVIF GetSnapshotUri, ISAPI picture, Dahua snapshot.cgi) polled at a
// fixed interval, as a FrameSource: the fallback when RTSP is unavailable.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "drivers/http/http_client.h"
#include "drivers/threaded_frame_source.h"

namespace icewatch::drivers {

struct SnapshotOptions {
  std::string url;
  http::HttpOptions http;  // user/password for digest, timeouts
  std::chrono::milliseconds interval{1000};
  FrameWatchOptions watch;
  void Check() const;
};

class SnapshotFrameSource : public ThreadedFrameSource {
 public:
  SnapshotFrameSource(std::string camera_id, SnapshotOptions options);
  ~SnapshotFrameSource() override;

 protected:
  void Open() override {}
  bool Read(cv::Mat* bgr) override;
  void Close() override {}

 private:
  SnapshotOptions options_;
  http::HttpClient http_;
  std::chrono::steady_clock::time_point next_{};
};

// Fetches and decodes one snapshot; throws DriverError (kAuth, kFault, kMalformedReply for a
// body that is not an image, transport errors).
cv::Mat FetchSnapshot(http::HttpClient& client, const std::string& url);

}  // namespace icewatch::drivers
