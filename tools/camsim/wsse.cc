#include "tools/camsim/wsse.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "tools/camsim/crypto_util.h"

namespace icewatch::camsim {
namespace {

pugi::xml_node ChildByLocalName(const pugi::xml_node& node, const char* local) {
  for (pugi::xml_node c : node.children()) {
    const char* name = c.name();
    const char* colon = std::strchr(name, ':');
    if (std::strcmp(colon ? colon + 1 : name, local) == 0) return c;
  }
  return {};
}

}  // namespace

std::optional<UsernameToken> FindUsernameToken(const pugi::xml_node& header) {
  const pugi::xml_node token =
      ChildByLocalName(ChildByLocalName(header, "Security"), "UsernameToken");
  if (!token) return std::nullopt;
  UsernameToken t;
  t.username = ChildByLocalName(token, "Username").text().get();
  const pugi::xml_node pw = ChildByLocalName(token, "Password");
  t.password = pw.text().get();
  const std::string type = pw.attribute("Type").value();
  t.password_digest = type.empty() || type.find("#PasswordDigest") != std::string::npos;
  t.nonce_b64 = ChildByLocalName(token, "Nonce").text().get();
  t.created = ChildByLocalName(token, "Created").text().get();
  return t;
}

const char* ToString(WsseResult r) {
  switch (r) {
    case WsseResult::kOk:
      return "ok";
    case WsseResult::kBadPassword:
      return "wrong username or password";
    case WsseResult::kStale:
      return "stale or future Created time";
    case WsseResult::kMalformed:
      return "malformed UsernameToken";
  }
  return "?";
}

std::string PasswordDigest(const std::string& nonce_raw, const std::string& created,
                           const std::string& password) {
  return Base64Encode(Sha1Raw(nonce_raw + created + password));
}

WsseResult CheckUsernameToken(const UsernameToken& token, const std::string& user,
                              const std::string& password,
                              std::chrono::system_clock::time_point device_now, double max_skew_s,
                              bool allow_text) {
  if (!token.password_digest) {
    if (!allow_text) return WsseResult::kBadPassword;
    return token.username == user && token.password == password ? WsseResult::kOk
                                                                : WsseResult::kBadPassword;
  }
  std::string nonce_raw;
  if (!Base64Decode(token.nonce_b64, &nonce_raw) || token.created.empty()) {
    return WsseResult::kMalformed;
  }
  const auto created = ParseXsDateTime(token.created);
  if (!created) return WsseResult::kMalformed;
  if (token.username != user ||
      PasswordDigest(nonce_raw, token.created, password) != token.password) {
    return WsseResult::kBadPassword;
  }
  const double skew = std::chrono::duration<double>(*created - device_now).count();
  if (std::abs(skew) > max_skew_s) return WsseResult::kStale;
  return WsseResult::kOk;
}

std::optional<std::chrono::system_clock::time_point> ParseXsDateTime(const std::string& s) {
  int y, mo, d, h, mi;
  double sec;
  int consumed = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%n", &y, &mo, &d, &h, &mi, &sec, &consumed) !=
      6) {
    return std::nullopt;
  }
  const std::string zone = s.substr(consumed);
  long offset_s = 0;
  if (zone == "Z" || zone.empty()) {
    offset_s = 0;
  } else {
    int zh = 0, zm = 0;
    if (zone.size() != 6 || (zone[0] != '+' && zone[0] != '-') ||
        std::sscanf(zone.c_str() + 1, "%2d:%2d", &zh, &zm) != 2) {
      return std::nullopt;
    }
    offset_s = (zone[0] == '+' ? 1 : -1) * (zh * 3600L + zm * 60L);
  }
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || sec < 0 || sec >= 61) {
    return std::nullopt;
  }
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  const time_t whole = timegm(&tm) - offset_s;
  return std::chrono::system_clock::from_time_t(whole) +
         std::chrono::duration_cast<std::chrono::system_clock::duration>(
             std::chrono::duration<double>(sec));
}

std::string FormatXsDateTime(std::chrono::system_clock::time_point t) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch());
  const long long millis = ms.count();
  const long long floor_s = millis >= 0 ? millis / 1000 : -((-millis + 999) / 1000);
  const time_t secs = static_cast<time_t>(floor_s);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(millis - floor_s * 1000));
  return buf;
}

}  // namespace icewatch::camsim
