#include "drivers/http/http_client.h"

#include <curl/curl.h>

#include <cctype>
#include <mutex>
#include <stdexcept>
#include <utility>

namespace icewatch::drivers::http {

namespace {

void GlobalInitOnce() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

struct Sink {
  std::string* body;
  std::size_t limit;
  bool overflow = false;
};

std::size_t WriteBody(char* data, std::size_t size, std::size_t count, void* user) {
  auto* sink = static_cast<Sink*>(user);
  const std::size_t n = size * count;
  if (sink->body->size() + n > sink->limit) {
    sink->overflow = true;
    return 0;  // aborts the transfer
  }
  sink->body->append(data, n);
  return n;
}

std::size_t WriteHeader(char* data, std::size_t size, std::size_t count, void* user) {
  auto* response = static_cast<HttpResponse*>(user);
  const std::size_t n = size * count;
  std::string line(data, n);
  const auto colon = line.find(':');
  if (colon != std::string::npos) {
    std::string name = line.substr(0, colon);
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    std::string value = line.substr(colon + 1);
    while (!value.empty() && (value.front() == ' ')) value.erase(0, 1);
    while (!value.empty() && (value.back() == '\r' || value.back() == '\n')) value.pop_back();
    if (name == "www-authenticate") response->www_authenticate = value;
  }
  return n;
}

long CurlAuth(AuthMethod method) {
  switch (method) {
    case AuthMethod::kNone:
      return CURLAUTH_NONE;
    case AuthMethod::kDigest:
      return CURLAUTH_DIGEST;
    case AuthMethod::kBasic:
      return CURLAUTH_BASIC;
    case AuthMethod::kAny:
      return CURLAUTH_ANY;
  }
  return CURLAUTH_DIGEST;
}

}  // namespace

void HttpOptions::Check() const {
  if (connect_timeout.count() <= 0) {
    throw std::invalid_argument("http connect_timeout must be > 0 ms, got " +
                                std::to_string(connect_timeout.count()));
  }
  if (total_timeout < connect_timeout) {
    throw std::invalid_argument("http total_timeout (" + std::to_string(total_timeout.count()) +
                                " ms) must be >= connect_timeout (" +
                                std::to_string(connect_timeout.count()) + " ms)");
  }
  if (max_body_bytes == 0) throw std::invalid_argument("http max_body_bytes must be > 0");
}

HttpClient::HttpClient(std::string camera_id, HttpOptions options)
    : camera_id_(std::move(camera_id)), options_(std::move(options)) {
  options_.Check();
  GlobalInitOnce();
}

HttpClient::~HttpClient() {
  if (curl_ != nullptr) curl_easy_cleanup(static_cast<CURL*>(curl_));
}

HttpResponse HttpClient::Perform(const HttpRequest& request, const std::string& operation) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool can_auth = !options_.user.empty() && options_.auth != AuthMethod::kNone;
  bool with_auth = can_auth && (!options_.auth_after_challenge || challenged_);
  HttpResponse response = PerformOnce(request, operation, /*fresh=*/false, with_auth);
  if (response.status == 401 && can_auth && !with_auth && !response.www_authenticate.empty()) {
    challenged_ = true;
    with_auth = true;
    response = PerformOnce(request, operation, /*fresh=*/false, with_auth);
  }
  if (response.status == 401 && with_auth) {
    response = PerformOnce(request, operation, /*fresh=*/true, with_auth);
  }
  return response;
}

HttpResponse HttpClient::PerformOnce(const HttpRequest& request, const std::string& operation,
                                     bool fresh, bool with_auth) {
  if (fresh && curl_ != nullptr) {
    curl_easy_cleanup(static_cast<CURL*>(curl_));
    curl_ = nullptr;
  }
  if (curl_ == nullptr) curl_ = curl_easy_init();
  CURL* curl = static_cast<CURL*>(curl_);
  if (curl == nullptr) {
    throw DriverError(ErrorKind::kUnreachable, camera_id_, operation, "curl_easy_init failed");
  }
  curl_easy_reset(curl);
  HttpResponse response;
  Sink sink{&response.body, options_.max_body_bytes};
  char error_buffer[CURL_ERROR_SIZE] = {0};
  curl_easy_setopt(curl, CURLOPT_URL, request.url.c_str());
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(curl, CURLOPT_ERRORBUFFER, error_buffer);
  curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS,
                   static_cast<long>(options_.connect_timeout.count()));
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, static_cast<long>(options_.total_timeout.count()));
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, WriteBody);
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &sink);
  curl_easy_setopt(curl, CURLOPT_HEADERFUNCTION, WriteHeader);
  curl_easy_setopt(curl, CURLOPT_HEADERDATA, &response);
  curl_easy_setopt(curl, CURLOPT_FOLLOWLOCATION, 0L);
  if (fresh) {
    curl_easy_setopt(curl, CURLOPT_FRESH_CONNECT, 1L);
    curl_easy_setopt(curl, CURLOPT_FORBID_REUSE, 1L);
  }
  if (with_auth) {
    curl_easy_setopt(curl, CURLOPT_HTTPAUTH, CurlAuth(options_.auth));
    curl_easy_setopt(curl, CURLOPT_USERNAME, options_.user.c_str());
    curl_easy_setopt(curl, CURLOPT_PASSWORD, options_.password.c_str());
  }
  if (request.method == "POST") {
    curl_easy_setopt(curl, CURLOPT_POST, 1L);
    curl_easy_setopt(curl, CURLOPT_POSTFIELDS, request.body.c_str());
    curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE, static_cast<long>(request.body.size()));
  } else if (request.method == "PUT") {
    // PUT with an in-memory body: a POST transfer with the method renamed.
    curl_easy_setopt(curl, CURLOPT_POST, 1L);
    curl_easy_setopt(curl, CURLOPT_POSTFIELDS, request.body.c_str());
    curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE, static_cast<long>(request.body.size()));
    curl_easy_setopt(curl, CURLOPT_CUSTOMREQUEST, "PUT");
  } else if (request.method != "GET") {
    curl_easy_setopt(curl, CURLOPT_CUSTOMREQUEST, request.method.c_str());
  }
  curl_slist* headers = nullptr;
  for (const auto& h : request.headers) headers = curl_slist_append(headers, h.c_str());
  headers = curl_slist_append(headers, "Expect:");  // no 100-continue round trip
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, headers);

  const auto start = std::chrono::steady_clock::now();
  const CURLcode code = curl_easy_perform(curl);
  response.elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::steady_clock::now() - start);
  curl_slist_free_all(headers);
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, nullptr);

  if (code != CURLE_OK) {
    std::string detail = request.method + " " + request.url + ": " +
                         (error_buffer[0] != 0 ? error_buffer : curl_easy_strerror(code));
    // A failed transfer leaves the connection in an unknown state: start afresh next time.
    curl_easy_cleanup(curl);
    curl_ = nullptr;
    if (code == CURLE_OPERATION_TIMEDOUT) {
      throw DriverError(ErrorKind::kTimeout, camera_id_, operation,
                        detail + " (after " + std::to_string(response.elapsed.count()) + " ms)");
    }
    if (code == CURLE_WRITE_ERROR && sink.overflow) {
      throw DriverError(
          ErrorKind::kMalformedReply, camera_id_, operation,
          detail + ": reply larger than " + std::to_string(options_.max_body_bytes) + " bytes");
    }
    if (code == CURLE_URL_MALFORMAT || code == CURLE_UNSUPPORTED_PROTOCOL) {
      throw DriverError(ErrorKind::kUnsupported, camera_id_, operation, detail);
    }
    throw DriverError(ErrorKind::kUnreachable, camera_id_, operation, detail);
  }
  curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &response.status);
  char* content_type = nullptr;
  curl_easy_getinfo(curl, CURLINFO_CONTENT_TYPE, &content_type);
  if (content_type != nullptr) response.content_type = content_type;
  return response;
}

std::string DescribeHttpError(const HttpResponse& response) {
  std::string text = "HTTP " + std::to_string(response.status);
  const bool textual = response.content_type.find("text") != std::string::npos ||
                       response.content_type.find("xml") != std::string::npos ||
                       response.content_type.empty();
  if (textual && !response.body.empty()) {
    std::string snippet = response.body.substr(0, 160);
    for (char& c : snippet) {
      if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    }
    text += ": " + snippet;
  }
  return text;
}

}  // namespace icewatch::drivers::http
