// A background frame reader: always holds the newest decoded frame.
#pragma once

#include <chrono>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "drivers/ptz_driver.h"

namespace icewatch::drivers {

struct Frame {
  cv::Mat image;                  // BGR, 8UC3
  Clock::time_point captured_at;  // our clock when the frame was decoded
  std::uint64_t sequence = 0;     // increases by one per decoded frame
};

struct FrameSourceHealth {
  bool connected = false;
  bool stalled = false;  // no new frame for stall_after
  bool frozen = false;   // identical frames for frozen_after
  std::uint64_t frames = 0;
  std::uint64_t reconnects = 0;
  std::optional<Clock::time_point> last_frame_at;
  std::string last_error;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual const std::string& camera_id() const = 0;
  virtual void Start() = 0;  // starts the background reader; returns at once
  virtual void Stop() = 0;   // joins the reader
  virtual std::optional<Frame> Latest() const = 0;
  // The first frame captured strictly after t, waiting at most timeout; nullopt on timeout.
  virtual std::optional<Frame> FrameAfter(Clock::time_point t,
                                          std::chrono::milliseconds timeout) = 0;
  virtual FrameSourceHealth Health() const = 0;
};

}  // namespace icewatch::drivers
