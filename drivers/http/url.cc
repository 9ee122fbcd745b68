#include "drivers/http/url.h"

#include <charconv>
#include <stdexcept>
#include <vector>

namespace icewatch::drivers::http {

namespace {

int DefaultPort(const std::string& scheme) {
  if (scheme == "http") return 80;
  if (scheme == "https") return 443;
  if (scheme == "rtsp") return 554;
  return 0;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

bool ParsePort(std::string_view s, int* port) {
  if (s.empty() || s.size() > 5) return false;
  int value = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size() || value <= 0 || value > 65535) return false;
  *port = value;
  return true;
}

}  // namespace

int Url::EffectivePort() const { return port != 0 ? port : DefaultPort(scheme); }

std::string Url::HostPort() const {
  std::string out;
  if (host.find(':') != std::string::npos) {
    out.append(1, '[').append(host).append(1, ']');
  } else {
    out = host;
  }
  if (port != 0) out.append(1, ':').append(std::to_string(port));
  return out;
}

std::string Url::ToString() const {
  std::string out = scheme + "://";
  if (!userinfo.empty()) out += userinfo + "@";
  return out + HostPort() + path;
}

Url ParseUrl(std::string_view text) {
  const std::string original(text);
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t' || text.front() == '\n' ||
                           text.front() == '\r')) {
    text.remove_prefix(1);
  }
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\n' ||
                           text.back() == '\r')) {
    text.remove_suffix(1);
  }
  const auto scheme_end = text.find("://");
  if (scheme_end == std::string_view::npos || scheme_end == 0) {
    throw std::invalid_argument("URL '" + original + "' has no scheme (expected e.g. http://host)");
  }
  Url url;
  url.scheme = Lower(text.substr(0, scheme_end));
  std::string_view rest = text.substr(scheme_end + 3);
  const auto path_start = rest.find_first_of("/?");
  std::string_view authority = rest.substr(0, path_start);
  url.path = path_start == std::string_view::npos ? "/" : std::string(rest.substr(path_start));
  if (!url.path.empty() && url.path.front() == '?') url.path.insert(0, 1, '/');
  const auto at = authority.rfind('@');
  if (at != std::string_view::npos) {
    url.userinfo = std::string(authority.substr(0, at));
    authority = authority.substr(at + 1);
  }
  if (!authority.empty() && authority.front() == '[') {  // IPv6 literal
    const auto close = authority.find(']');
    if (close == std::string_view::npos) {
      throw std::invalid_argument("URL '" + original + "' has an unterminated IPv6 host");
    }
    url.host = std::string(authority.substr(1, close - 1));
    authority = authority.substr(close + 1);
    if (!authority.empty() && authority.front() == ':') authority.remove_prefix(1);
  } else {
    const auto colon = authority.find(':');
    url.host = std::string(authority.substr(0, colon));
    authority = colon == std::string_view::npos ? std::string_view() : authority.substr(colon + 1);
  }
  if (url.host.empty()) throw std::invalid_argument("URL '" + original + "' has no host");
  if (!authority.empty()) {
    // A doubled port ("host:80:80", seen in the field) keeps the first one.
    const auto second = authority.find(':');
    if (!ParsePort(authority.substr(0, second), &url.port)) {
      throw std::invalid_argument("URL '" + original + "' has a bad port '" +
                                  std::string(authority) + "'");
    }
  }
  return url;
}

bool IsPrivateOrLoopbackHost(std::string_view host) {
  const std::string h = Lower(host);
  if (h == "localhost" || h == "::1" || h == "0.0.0.0") return true;
  std::vector<int> octets;
  std::string_view rest = h;
  while (!rest.empty()) {
    const auto dot = rest.find('.');
    const std::string_view part = rest.substr(0, dot);
    int value = 0;
    auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), value);
    if (ec != std::errc() || ptr != part.data() + part.size() || value < 0 || value > 255) {
      return false;
    }
    octets.push_back(value);
    if (dot == std::string_view::npos) break;
    rest = rest.substr(dot + 1);
  }
  if (octets.size() != 4) return false;
  return octets[0] == 10 || octets[0] == 127 ||
         (octets[0] == 172 && octets[1] >= 16 && octets[1] <= 31) ||
         (octets[0] == 192 && octets[1] == 168) || (octets[0] == 169 && octets[1] == 254);
}

std::string RewriteDeviceUrl(std::string_view advertised, const Url& configured) {
  Url url = ParseUrl(advertised);  // also drops a doubled port
  const bool same_host = Lower(url.host) == Lower(configured.host);
  if (!same_host && IsPrivateOrLoopbackHost(url.host)) {
    url.host = configured.host;
    // The service port of a NAT-forwarded camera is the configured one; other schemes (RTSP)
    // keep their advertised port, which is all we know.
    if (url.scheme == configured.scheme) url.port = configured.port;
  }
  return url.ToString();
}

}  // namespace icewatch::drivers::http
