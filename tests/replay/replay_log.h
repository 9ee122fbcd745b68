// Recorded camera exchanges (tests/replay/README.md) and a loopback server that replays them.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace icewatch::replay {

struct Exchange {
  int line = 0;  // where it starts in the log
  std::string method;
  std::string path;
  std::vector<std::string> must_contain;  // substrings of "METHOD PATH?query\nheaders\nbody"
  int status = 200;
  std::string content_type;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;
};

struct ReplayLog {
  std::map<std::string, std::string> header;  // "# key: value" lines at the top
  std::vector<Exchange> exchanges;
};

// Throws std::runtime_error naming the file and line of a malformed log.
ReplayLog LoadReplayLog(const std::string& path);

// Serves the exchanges on 127.0.0.1:<free port>: each request gets the first unused exchange
// that matches it (once all are used, the last matching one, preferring exact paths over
// wildcards); no match -> HTTP 599, recorded.
class ReplayServer {
 public:
  explicit ReplayServer(ReplayLog log);
  ~ReplayServer();
  int port() const { return port_; }
  std::vector<std::string> Unmatched() const;
  std::vector<int> UnusedLines() const;  // exchanges never served

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
};

}  // namespace icewatch::replay
