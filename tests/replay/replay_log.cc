#include "tests/replay/replay_log.h"

#include <httplib.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace icewatch::replay {

namespace {
std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

void ReplaceAll(std::string* s, const std::string& from, const std::string& to) {
  for (auto pos = s->find(from); pos != std::string::npos; pos = s->find(from, pos + to.size())) {
    s->replace(pos, from.size(), to);
  }
}
}  // namespace

ReplayLog LoadReplayLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  ReplayLog log;
  std::string line;
  int n = 0;
  Exchange* current = nullptr;
  enum { kHeader, kResponseHead, kBody } state = kHeader;
  std::vector<std::string> body_lines;
  auto finish = [&] {
    if (current == nullptr) return;
    std::string body;
    for (std::size_t i = 0; i < body_lines.size(); ++i) body += (i ? "\n" : "") + body_lines[i];
    current->body = body;
    body_lines.clear();
  };
  auto bad = [&](const std::string& why) {
    throw std::runtime_error(path + ":" + std::to_string(n) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.rfind(">>> ", 0) == 0) {
      finish();
      log.exchanges.emplace_back();
      current = &log.exchanges.back();
      current->line = n;
      std::string rest = line.substr(4);
      std::vector<std::string> parts;
      for (auto pos = rest.find(" && ");; pos = rest.find(" && ")) {
        parts.push_back(Trim(rest.substr(0, pos)));
        if (pos == std::string::npos) break;
        rest = rest.substr(pos + 4);
      }
      std::istringstream first(parts[0]);
      first >> current->method >> current->path;
      if (current->method.empty() || current->path.empty() || current->path[0] != '/') {
        bad("expected '>>> METHOD /path [&& substring]...'");
      }
      current->must_contain.assign(parts.begin() + 1, parts.end());
      state = kResponseHead;
      continue;
    }
    if (state == kHeader) {
      if (line.rfind("# ", 0) == 0) {
        const auto colon = line.find(':');
        if (colon != std::string::npos) {
          log.header[Trim(line.substr(2, colon - 2))] = Trim(line.substr(colon + 1));
        }
      } else if (!Trim(line).empty()) {
        bad("text before the first '>>>' must be '# key: value' comments");
      }
      continue;
    }
    if (state == kResponseHead) {
      if (line.rfind("<<< ", 0) == 0) {
        std::istringstream head(line.substr(4));
        head >> current->status >> current->content_type;
        if (current->status < 100 || current->status > 599) bad("bad status in '<<<' line");
        continue;
      }
      if (line.rfind("+ ", 0) == 0) {
        const auto colon = line.find(':');
        if (colon == std::string::npos) bad("header line must be '+ Name: value'");
        current->headers.emplace_back(Trim(line.substr(2, colon - 2)),
                                      Trim(line.substr(colon + 1)));
        continue;
      }
      if (current->status == 0) bad("expected '<<< STATUS [content-type]' after '>>>'");
      state = kBody;
    }
    body_lines.push_back(line);
  }
  finish();
  for (const auto& e : log.exchanges) {
    if (e.status == 0) throw std::runtime_error(path + ":" + std::to_string(e.line) + ": no '<<<'");
  }
  if (log.exchanges.empty()) throw std::runtime_error(path + ": no exchanges");
  return log;
}

struct ReplayServer::Impl {
  ReplayLog log;
  httplib::Server server;
  std::thread thread;
  mutable std::mutex mutex;
  std::vector<bool> used;
  std::vector<std::string> unmatched;
  int port = 0;

  void Handle(const httplib::Request& req, httplib::Response& res) {
    std::string text = req.method + " " + req.path;
    if (!req.params.empty()) {
      text += "?";
      bool first = true;
      for (const auto& [k, v] : req.params) {
        text += (first ? "" : "&") + k + "=" + v;
        first = false;
      }
    }
    text += "\n";
    for (const auto& [k, v] : req.headers) text += k + ": " + v + "\n";
    text += "\n" + req.body;
    std::lock_guard<std::mutex> lock(mutex);
    int chosen = -1, last_match = -1;
    for (std::size_t i = 0; i < log.exchanges.size(); ++i) {
      const Exchange& e = log.exchanges[i];
      const bool path_ok = !e.path.empty() && e.path.back() == '*'
                               ? req.path.rfind(e.path.substr(0, e.path.size() - 1), 0) == 0
                               : e.path == req.path;
      if (e.method != req.method || !path_ok) continue;
      bool ok = true;
      for (const auto& s : e.must_contain) ok = ok && text.find(s) != std::string::npos;
      if (!ok) continue;
      const bool wildcard = e.path.back() == '*';
      if (last_match < 0 || !wildcard ||
          log.exchanges[static_cast<std::size_t>(last_match)].path.back() == '*') {
        last_match = static_cast<int>(i);
      }
      if (!used[i]) {
        chosen = static_cast<int>(i);
        break;
      }
    }
    if (chosen < 0) chosen = last_match;
    if (chosen < 0) {
      unmatched.push_back(req.method + " " + req.path);
      if (std::getenv("ICEWATCH_REPLAY_DEBUG") != nullptr)
        std::fprintf(stderr, "UNMATCHED:\n%s\n", text.c_str());
      res.status = 599;
      res.set_content("no recorded exchange matches this request", "text/plain");
      return;
    }
    used[static_cast<std::size_t>(chosen)] = true;
    const Exchange& e = log.exchanges[static_cast<std::size_t>(chosen)];
    std::string body = e.body;
    const std::string host = "127.0.0.1:" + std::to_string(port);
    ReplaceAll(&body, "{{HOST}}", host);
    ReplaceAll(&body, "{{PORT}}", std::to_string(port));
    res.status = e.status;
    for (const auto& [k, v] : e.headers) {
      std::string value = v;
      ReplaceAll(&value, "{{HOST}}", host);
      res.set_header(k, value);
    }
    res.set_content(body, e.content_type.empty() ? "text/plain" : e.content_type);
  }
};

ReplayServer::ReplayServer(ReplayLog log) : impl_(std::make_unique<Impl>()) {
  impl_->log = std::move(log);
  impl_->used.assign(impl_->log.exchanges.size(), false);
  auto handler = [this](const httplib::Request& req, httplib::Response& res) {
    impl_->Handle(req, res);
  };
  impl_->server.Get(".*", handler);
  impl_->server.Post(".*", handler);
  impl_->server.Put(".*", handler);
  port_ = impl_->server.bind_to_any_port("127.0.0.1");
  if (port_ <= 0) throw std::runtime_error("replay server: cannot bind a loopback port");
  impl_->port = port_;
  impl_->thread = std::thread([this] { impl_->server.listen_after_bind(); });
  while (!impl_->server.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

ReplayServer::~ReplayServer() {
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::vector<std::string> ReplayServer::Unmatched() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->unmatched;
}

std::vector<int> ReplayServer::UnusedLines() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<int> out;
  for (std::size_t i = 0; i < impl_->used.size(); ++i) {
    if (!impl_->used[i]) out.push_back(impl_->log.exchanges[i].line);
  }
  return out;
}

}  // namespace icewatch::replay
