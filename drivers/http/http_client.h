// A small libcurl easy-handle wrapper: connect/total timeouts, HTTP digest auth, typed errors.
// One client per camera; calls are serialised (a camera answers one request at a time anyway).
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "drivers/ptz_driver.h"

namespace icewatch::drivers::http {

enum class AuthMethod { kNone, kDigest, kBasic, kAny };

struct HttpOptions {
  std::chrono::milliseconds connect_timeout{3000};
  std::chrono::milliseconds total_timeout{8000};  // bounds a slow, dribbling reply too
  std::string user;
  std::string password;
  AuthMethod auth = AuthMethod::kDigest;  // used only when user is set
  std::size_t max_body_bytes = 32u << 20;
  // Send requests without HTTP auth until the camera challenges (401). For ONVIF: a camera that
  // takes WS-Security must get the full body at once, and curl's digest negotiation would first
  // send an empty POST. After one challenge, later requests use HTTP auth from the start.
  bool auth_after_challenge = false;
  void Check() const;  // throws std::invalid_argument naming the bad field
};

struct HttpRequest {
  std::string method = "GET";  // GET, POST, PUT
  std::string url;
  std::string body;
  std::vector<std::string> headers;  // "Name: value"
};

struct HttpResponse {
  long status = 0;
  std::string body;
  std::string content_type;
  std::string www_authenticate;  // the last challenge, if any
  std::chrono::milliseconds elapsed{0};
};

class HttpClient {
 public:
  HttpClient(std::string camera_id, HttpOptions options);
  ~HttpClient();
  HttpClient(const HttpClient&) = delete;
  HttpClient& operator=(const HttpClient&) = delete;

  // Returns any HTTP status; throws DriverError (kUnreachable, kTimeout) for transport failures,
  // naming `operation`. A final 401 is retried once on a fresh connection, because a camera may
  // reject a stale digest nonce on a kept-alive connection.
  HttpResponse Perform(const HttpRequest& request, const std::string& operation);

  const std::string& camera_id() const { return camera_id_; }
  const HttpOptions& options() const { return options_; }

 private:
  HttpResponse PerformOnce(const HttpRequest& request, const std::string& operation, bool fresh,
                           bool with_auth);

  std::string camera_id_;
  HttpOptions options_;
  std::mutex mutex_;
  void* curl_ = nullptr;  // CURL*, kept for connection reuse
  bool challenged_ = false;
};

// Short human text for an HTTP error reply: status and the start of a text body.
std::string DescribeHttpError(const HttpResponse& response);

}  // namespace icewatch::drivers::http
