#include "tests/camsim_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace icewatch::testing {

CamsimProcess::CamsimProcess(const std::vector<std::string>& extra_args, double ready_timeout_s) {
  char tmpl[] = "/tmp/camsim-test-XXXXXX";
  const int log_fd = mkstemp(tmpl);
  if (log_fd < 0) throw std::runtime_error("mkstemp failed");
  log_path_ = tmpl;
  int out[2];
  if (pipe(out) != 0) throw std::runtime_error("pipe failed");
  std::vector<std::string> args = {std::string(ICEWATCH_BIN_DIR) + "/icewatch-camsim", "--scenario",
                                   std::string(ICEWATCH_SHARED_DIR) + "/scenarios/reservoir-a.json",
                                   "--port-base", "0"};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  std::vector<char*> argv;  // built before fork: the child only execs
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_ = fork();
  if (pid_ == 0) {
    dup2(out[1], 1);
    dup2(log_fd, 2);
    close(out[0]);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(out[1]);
  close(log_fd);
  // Read stdout until the ready line (or the deadline / exit).
  std::string line;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(ready_timeout_s);
  bool have_line = false;
  while (!have_line && std::chrono::steady_clock::now() < deadline) {
    pollfd p{out[0], POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    char c;
    const ssize_t n = read(out[0], &c, 1);
    if (n <= 0) break;  // camsim exited
    if (c == '\n') {
      have_line = true;
    } else {
      line += c;
    }
  }
  // Keep the pipe drained in the background is unnecessary: camsim prints only the ready line.
  close(out[0]);
  if (!have_line) {
    const std::string log = Log();
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    throw std::runtime_error("icewatch-camsim gave no ready line; stderr:\n" + log);
  }
  ready_ = nlohmann::json::parse(line);
  for (const auto& c : ready_.at("cameras")) {
    CamsimCamera cam;
    cam.id = c.at("id");
    cam.onvif = c.at("onvif");
    cam.isapi = c.at("isapi");
    cam.snapshot = c.at("snapshot");
    cam.rtsp = c.at("rtsp");
    cam.control = c.at("control");
    cam.http_base = cam.onvif.substr(0, cam.onvif.find('/', 7));
    cameras_.push_back(cam);
  }
}

bool CamsimProcess::Running() {
  if (pid_ <= 0) return false;
  return waitpid(pid_, nullptr, WNOHANG) == 0;
}

std::string CamsimProcess::Log() const {
  std::ifstream in(log_path_);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CamsimProcess::~CamsimProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    for (int i = 0; i < 100; ++i) {
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  if (!log_path_.empty()) unlink(log_path_.c_str());
}

}  // namespace icewatch::testing
