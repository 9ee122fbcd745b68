#include "tests/e2e/daemon_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>

namespace icewatch::e2e {

namespace fs = std::filesystem;

std::string MakeTempDir(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("icewatch_e2e_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

nlohmann::json FakeSiteConfig(const std::string& dir, const std::string& west_url,
                              const std::string& east_url, double interval_s) {
  using Json = nlohmann::json;
  { std::ofstream(dir + "/token") << "e2e-token-0123456789abcdef\n"; }
  Json lens = {{"width_px", 1920},
               {"height_px", 1080},
               {"pixel_um", 2.9},
               {"zoom_curve_mm", {{0, 4.8}, {1, 120}}}};
  Json timeouts = {{"steady_s", 0.05}, {"move_s", 3}, {"frame_s", 1}, {"backoff_max_s", 2}};
  return {
      {"format", "icewatchd-config/1"},
      {"site",
       {{"origin", {{"lat_deg", 41.2}, {"lon_deg", 116.6}, {"h_m", 1450}}},
        {"surface", {{"up_m", 0.0}}},
        {"shoreline_enu", {{-150, -100}, {150, -100}, {150, 100}, {-150, 100}}}}},
      {"cameras",
       {{{"id", "cam-west"},
         {"driver", "fake"},
         {"url", west_url},
         {"position", {{"enu", {-90, -125, 8.2}}}},
         {"lens", lens},
         {"timeouts", timeouts}},
        {{"id", "cam-east"},
         {"driver", "fake"},
         {"url", east_url},
         {"position", {{"enu", {90, -125, 8.2}}}},
         {"lens", lens},
         {"timeouts", timeouts}}}},
      {"patrols",
       {{{"name", "sweep"},
         {"schedule", {{"interval_s", interval_s}}},
         {"stations",
          {{{"name", "s1"},
            {"cameras",
             {{"cam-west", {{"pan_deg", 20}, {"tilt_deg", 5}, {"zoom", 0.1}}},
              {"cam-east", {{"pan_deg", -20}, {"tilt_deg", 5}, {"zoom", 0.1}}}}}},
           {{"name", "s2"},
            {"cameras",
             {{"cam-west", {{"pan_deg", 40}, {"tilt_deg", 4}, {"zoom", 0.2}}},
              {"cam-east", {{"pan_deg", -40}, {"tilt_deg", 4}, {"zoom", 0.2}}}}}},
           {{"name", "s3"},
            {"cameras",
             {{"cam-west", {{"pan_deg", 60}, {"tilt_deg", 3}, {"zoom", 0.3}}},
              {"cam-east", {{"pan_deg", -60}, {"tilt_deg", 3}, {"zoom", 0.3}}}}}}}}}}},
      {"storage", {{"database", dir + "/state/icewatch.db"}, {"image_dir", dir + "/state/images"}}},
      {"api", {{"bind", "127.0.0.1"}, {"port", 0}, {"token_file", dir + "/token"}}},
      {"measurement", {{"method", "fixed"}, {"fixed_area_m2", 21000}}},
      {"logging", {{"level", "info"}}}};
}

nlohmann::json DemoSiteConfig(const std::string& dir,
                              const std::map<std::string, std::string>& onvif_urls,
                              const std::string& calibration_file, int max_stations,
                              const std::string& token, const std::string& camera_password,
                              bool shore_pass) {
  std::ifstream in(std::string(ICEWATCH_SOURCE_DIR) + "/config/demo.json");
  nlohmann::json c = nlohmann::json::parse(in);
  { std::ofstream(dir + "/camera.pass") << camera_password << "\n"; }
  { std::ofstream(dir + "/token") << token << "\n"; }
  c["site"]["calibration_file"] = calibration_file;
  for (auto& cam : c["cameras"]) {
    auto url = onvif_urls.find(cam["id"].get<std::string>());
    if (url == onvif_urls.end()) {
      throw std::runtime_error("DemoSiteConfig: no simulated camera " + cam["id"].dump());
    }
    cam["url"] = url->second;
    cam["password_file"] = dir + "/camera.pass";
  }
  nlohmann::json& patrol = c["patrols"][0];
  patrol["generate"]["max_stations"] = max_stations;
  if (!shore_pass) {
    patrol["generate"].erase("shore_gsd_m");
    patrol["generate"].erase("max_shore_stations");
  }
  patrol["schedule"] = {{"interval_s", 86400}};
  c["storage"]["database"] = dir + "/state/icewatch.db";
  c["storage"]["image_dir"] = dir + "/state/images";
  c["api"]["port"] = 0;
  c["api"]["token_file"] = dir + "/token";
  c["logging"]["level"] = "info";
  return c;
}

DaemonProcess::~DaemonProcess() {
  if (pid_ > 0) StopAndWait(SIGKILL, std::chrono::seconds(5));
  if (reader_.joinable()) reader_.join();
}

std::string DaemonProcess::WriteConfig(const nlohmann::json& config, const std::string& name) {
  std::string path = dir_ + "/" + name;
  std::ofstream(path) << config.dump(2);
  return path;
}

void DaemonProcess::ReadLoop(int fd) {
  char buf[4096];
  while (true) {
    ssize_t n = read(fd, buf, sizeof buf);
    if (n <= 0) break;
    std::lock_guard lock(mutex_);
    log_.append(buf, static_cast<size_t>(n));
  }
  close(fd);
}

bool DaemonProcess::Start(const std::string& config_path,
                          const std::map<std::string, std::string>& env,
                          std::chrono::seconds timeout) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  const std::string bin = std::string(ICEWATCH_BIN_DIR) + "/icewatchd";
  {
    std::lock_guard lock(mutex_);
    log_.clear();
  }
  pid_ = fork();
  if (pid_ == 0) {
    dup2(fds[1], STDERR_FILENO);
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    unsetenv("NOTIFY_SOCKET");
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    execl(bin.c_str(), bin.c_str(), "--config", config_path.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  if (reader_.joinable()) reader_.join();
  reader_ = std::thread([this, fd = fds[0]] { ReadLoop(fd); });
  const std::regex ready(R"(api listening on http://[0-9.]+:([0-9]+))");
  auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    std::smatch m;
    std::string log = Log();
    if (std::regex_search(log, m, ready)) {
      port_ = std::stoi(m[1]);
      return true;
    }
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

int DaemonProcess::StopAndWait(int sig, std::chrono::seconds timeout) {
  if (pid_ <= 0) return -1;
  kill(pid_, sig);
  auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      if (reader_.joinable()) reader_.join();
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      return 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
  return -1;
}

int DaemonProcess::Signal(int sig) { return pid_ > 0 ? kill(pid_, sig) : -1; }

bool DaemonProcess::WaitForLog(const std::string& needle, std::chrono::milliseconds timeout) {
  auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (Log().find(needle) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::string DaemonProcess::Log() const {
  std::lock_guard lock(mutex_);
  return log_;
}

int RunIcewatchd(const std::vector<std::string>& args, std::string* output) {
  std::string cmd = std::string(ICEWATCH_BIN_DIR) + "/icewatchd";
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) output->append(buf, n);
  int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace icewatch::e2e
