// RTSP/H.264 for every camera through gst-rtsp-server: one server (port) per camera with the
// mount /<camera id>; appsrc -> videoconvert -> x264enc (zerolatency, ultrafast) -> rtph264pay.
// Frames are rendered only while a client is watching, at frame_rate, from the head's current
// true pointing; faults: stall (stop pushing), frozen (repeat one frame), drop (close sessions),
// unavailable (refuse new clients, used while rebooting). No RTSP authentication.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tools/camsim/camera_context.h"

namespace icewatch::camsim {

class RtspService {
 public:
  struct Options {
    int frame_rate = 5;
    int key_interval_frames = 5;
    int bitrate_kbps = 4000;
    void Check() const;
  };

  explicit RtspService(Options options);
  ~RtspService();
  RtspService(const RtspService&) = delete;
  RtspService& operator=(const RtspService&) = delete;

  // Adds a camera before Start; port 0 picks a free one. camera must outlive the service.
  void AddCamera(CameraContext* camera, int port);
  // Attaches the servers and runs the GLib main loop in a thread; sets each camera's rtsp_port.
  void Start();
  void Stop();

  void DropSessions(const std::string& camera_id);
  void SetUnavailable(const std::string& camera_id, bool unavailable);

  struct Mount;  // one camera's server, factory and pusher thread (rtsp_server.cc)

 private:
  Options options_;
  std::vector<std::unique_ptr<Mount>> mounts_;
  void* context_ = nullptr;  // GMainContext*
  void* loop_ = nullptr;     // GMainLoop*
  std::thread loop_thread_;
  std::atomic<bool> running_{false};
};

}  // namespace icewatch::camsim
