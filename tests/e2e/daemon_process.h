// Starts the real icewatchd binary for end-to-end tests: writes its config into a private temp
// dir, waits for the "api listening" line, keeps its stderr, and stops it by pid.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace icewatch::e2e {

// A valid config with two "fake" cameras (options in the fake:// URLs) and one patrol.
nlohmann::json FakeSiteConfig(const std::string& dir, const std::string& west_url,
                              const std::string& east_url, double interval_s);

// config/demo.json pointed at running simulated cameras (id -> ONVIF device service URL), with
// its state, token and password files in dir, the calibration file given, a patrol of
// max_stations (due at once, then daily or by POST), any free API port, info logging. The
// demo's shore pass (27 one-camera stations on reservoir-a) only with shore_pass: the
// end-to-end tests keep their short plans.
nlohmann::json DemoSiteConfig(const std::string& dir,
                              const std::map<std::string, std::string>& onvif_urls,
                              const std::string& calibration_file, int max_stations,
                              const std::string& token, const std::string& camera_password,
                              bool shore_pass = false);

class DaemonProcess {
 public:
  explicit DaemonProcess(std::string dir) : dir_(std::move(dir)) {}
  ~DaemonProcess();

  std::string WriteConfig(const nlohmann::json& config, const std::string& name = "icewatch.json");
  // Starts icewatchd --config path; true once the ready line appeared (port() is then valid).
  bool Start(const std::string& config_path, const std::map<std::string, std::string>& env = {},
             std::chrono::seconds timeout = std::chrono::seconds(15));
  // Sends sig; returns the exit status (WEXITSTATUS, or 128+signal), -1 on timeout.
  int Signal(int sig);
  int StopAndWait(int sig, std::chrono::seconds timeout);
  bool WaitForLog(const std::string& needle, std::chrono::milliseconds timeout);
  std::string Log() const;
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  const std::string& dir() const { return dir_; }

 private:
  void ReadLoop(int fd);

  std::string dir_;
  pid_t pid_ = -1;
  int port_ = 0;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::string log_;
};

// Runs icewatchd with args; returns the exit code and fills output (stdout + stderr).
int RunIcewatchd(const std::vector<std::string>& args, std::string* output);

std::string MakeTempDir(const std::string& name);

}  // namespace icewatch::e2e
