// URL splitting and the XAddr host rewrite (cameras advertise addresses a client cannot use).
#pragma once

#include <string>
#include <string_view>

namespace icewatch::drivers::http {

struct Url {
  std::string scheme;  // "http", "https", "rtsp"
  std::string host;
  int port = 0;      // 0 = scheme default
  std::string path;  // with query, starting at '/'; "/" if absent
  std::string userinfo;

  int EffectivePort() const;
  std::string HostPort() const;  // host[:port] as in the original (port omitted when 0)
  std::string ToString() const;
};

// Throws std::invalid_argument naming the URL when it has no scheme or host.
Url ParseUrl(std::string_view text);

// Rewrites a device-advertised address (service XAddr, stream or snapshot URI) to the host the
// user configured when the advertised host is unusable: a private/NAT address or loopback that
// differs from the configured host, or a doubled port ("host:80:80"). The advertised port is kept
// when it differs from the configured one for a different scheme (RTSP on 554), otherwise the
// configured port is used.
std::string RewriteDeviceUrl(std::string_view advertised, const Url& configured);

// True for 10/8, 172.16/12, 192.168/16, 169.254/16, 127/8 and "localhost".
bool IsPrivateOrLoopbackHost(std::string_view host);

}  // namespace icewatch::drivers::http
