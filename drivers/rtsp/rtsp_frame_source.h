// RTSP (H.264/H.265) frames through OpenCV's FFmpeg backend over RTSP/TCP, with open and read
// timeouts, in the shared background reader. Sets OPENCV_FFMPEG_CAPTURE_OPTIONS (TCP, short
// probe) for the process unless the environment already has it.
#pragma once

#include <chrono>
#include <memory>
#include <opencv2/videoio.hpp>
#include <string>

#include "drivers/threaded_frame_source.h"

namespace icewatch::drivers {

struct RtspOptions {
  std::string url;  // rtsp://[user:password@]host[:port]/path
  std::chrono::milliseconds open_timeout{5000};
  std::chrono::milliseconds read_timeout{3000};  // FFmpeg gives up on a silent stream after this
  FrameWatchOptions watch;
  void Check() const;
};

class RtspFrameSource : public ThreadedFrameSource {
 public:
  RtspFrameSource(std::string camera_id, RtspOptions options);
  ~RtspFrameSource() override;

 protected:
  void Open() override;
  bool Read(cv::Mat* bgr) override;
  void Close() override;

 private:
  RtspOptions options_;
  std::unique_ptr<cv::VideoCapture> capture_;
};

// Puts user:password into an rtsp:// URL that has none (percent-encoding them).
std::string WithCredentials(const std::string& url, const std::string& user,
                            const std::string& password);

}  // namespace icewatch::drivers
