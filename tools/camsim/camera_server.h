// One camera's HTTP side: ONVIF SOAP (/onvif/*), ISAPI (/ISAPI/*) and the JPEG snapshot on
// its HTTP port, with HTTP digest (and WS-Security for ONVIF) and the injected faults; plus a
// control server on its own port: GET/POST /control/faults, GET /control/status.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "tools/camsim/camera_context.h"
#include "tools/camsim/http_digest.h"

namespace httplib {
class Server;
}

namespace icewatch::camsim {

struct RtspHooks {
  std::function<void()> drop_sessions;        // close every RTSP session of the camera
  std::function<void(bool)> set_unavailable;  // refuse new RTSP clients while rebooting
};

class CameraServer {
 public:
  // camera must outlive the server; its http_port is set by Start when it asked for port 0.
  CameraServer(CameraContext* camera, RtspHooks rtsp);
  ~CameraServer();
  CameraServer(const CameraServer&) = delete;
  CameraServer& operator=(const CameraServer&) = delete;

  // Binds both ports (0 = any free port); throws std::runtime_error naming the port.
  void Start(int http_port, int control_port);
  void Stop();
  int control_port() const { return control_port_; }

  // Applies a faults update (control JSON shape, see faults.h); throws std::invalid_argument.
  void ApplyFaults(const nlohmann::json& update, const std::string& context);

 private:
  void StartHttp();
  void Reboot(double seconds);
  void RegisterRoutes(httplib::Server* server);

  CameraContext* camera_;
  RtspHooks rtsp_;
  DigestAuth digest_;
  std::mutex http_mutex_;  // guards http_, http_thread_ across reboots
  std::unique_ptr<httplib::Server> http_;
  std::thread http_thread_;
  std::unique_ptr<httplib::Server> control_;
  std::thread control_thread_;
  std::thread reboot_thread_;
  int control_port_ = 0;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> rebooting_{false};
};

}  // namespace icewatch::camsim
