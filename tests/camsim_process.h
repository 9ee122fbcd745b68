// Test helper: starts icewatch-camsim on free loopback ports, waits for its JSON ready line,
// and stops it (SIGTERM, then SIGKILL) when destroyed.
#pragma once

#include <sys/types.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace icewatch::testing {

struct CamsimCamera {
  std::string id, onvif, isapi, snapshot, rtsp, control;
  std::string http_base;  // "http://127.0.0.1:port"
};

class CamsimProcess {
 public:
  // extra_args are appended to "--scenario <reservoir-a> --port-base 0". Throws on failure
  // (with camsim's stderr in the message).
  explicit CamsimProcess(const std::vector<std::string>& extra_args = {},
                         double ready_timeout_s = 30.0);
  ~CamsimProcess();
  CamsimProcess(const CamsimProcess&) = delete;
  CamsimProcess& operator=(const CamsimProcess&) = delete;

  const std::vector<CamsimCamera>& cameras() const { return cameras_; }
  const nlohmann::json& ready() const { return ready_; }
  std::string Log() const;  // camsim's stderr so far
  bool Running();

 private:
  pid_t pid_ = -1;
  std::string log_path_;
  nlohmann::json ready_;
  std::vector<CamsimCamera> cameras_;
};

inline constexpr const char* kCamsimUser = "admin";
inline constexpr const char* kCamsimPassword = "camsim";

}  // namespace icewatch::testing
