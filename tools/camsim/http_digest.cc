#include "tools/camsim/http_digest.h"

#include <cctype>
#include <chrono>
#include <cstdio>

#include "tools/camsim/crypto_util.h"

namespace icewatch::camsim {
namespace {

long NowSeconds() {
  return static_cast<long>(std::chrono::duration_cast<std::chrono::seconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count());
}

}  // namespace

std::map<std::string, std::string> ParseDigestParams(const std::string& header) {
  std::map<std::string, std::string> out;
  size_t i = 0;
  while (i < header.size() && std::isspace(static_cast<unsigned char>(header[i]))) ++i;
  if (header.compare(i, 6, "Digest") != 0 && header.compare(i, 6, "digest") != 0) return out;
  i += 6;
  while (i < header.size()) {
    while (i < header.size() &&
           (std::isspace(static_cast<unsigned char>(header[i])) || header[i] == ',')) {
      ++i;
    }
    const size_t eq = header.find('=', i);
    if (eq == std::string::npos) break;
    std::string key = header.substr(i, eq - i);
    while (!key.empty() && std::isspace(static_cast<unsigned char>(key.back()))) key.pop_back();
    for (char& c : key) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    i = eq + 1;
    std::string value;
    if (i < header.size() && header[i] == '"') {
      ++i;
      while (i < header.size() && header[i] != '"') {
        if (header[i] == '\\' && i + 1 < header.size()) ++i;
        value += header[i++];
      }
      ++i;  // closing quote
    } else {
      while (i < header.size() && header[i] != ',') value += header[i++];
      while (!value.empty() && std::isspace(static_cast<unsigned char>(value.back()))) {
        value.pop_back();
      }
    }
    out[key] = value;
  }
  return out;
}

DigestAuth::DigestAuth(std::string realm, std::string user, std::string password,
                       double nonce_lifetime_s)
    : realm_(std::move(realm)),
      user_(std::move(user)),
      password_(std::move(password)),
      nonce_lifetime_s_(nonce_lifetime_s),
      secret_(RandomBytes(16)) {}

std::string DigestAuth::MakeNonce(long issued_s) const {
  char hex[24];
  std::snprintf(hex, sizeof(hex), "%lx", static_cast<unsigned long>(issued_s));
  return std::string(hex) + "." + Md5Hex(std::string(hex) + ":" + secret_).substr(0, 16);
}

std::string DigestAuth::Challenge(bool stale) const {
  return "Digest realm=\"" + realm_ + "\", qop=\"auth\", algorithm=MD5, nonce=\"" +
         MakeNonce(NowSeconds()) + "\", opaque=\"" + Md5Hex(realm_).substr(0, 16) + "\"" +
         (stale ? ", stale=true" : "");
}

DigestAuth::Result DigestAuth::Check(const std::string& authorization, const std::string& method,
                                     const std::string& target) const {
  const auto p = ParseDigestParams(authorization);
  if (p.empty()) return Result::kMissing;
  auto get = [&](const char* k) {
    auto it = p.find(k);
    return it == p.end() ? std::string() : it->second;
  };
  const std::string nonce = get("nonce");
  const size_t dot = nonce.find('.');
  if (dot == std::string::npos) return Result::kBad;
  unsigned long issued_u = 0;
  if (std::sscanf(nonce.substr(0, dot).c_str(), "%lx", &issued_u) != 1) return Result::kBad;
  const long issued = static_cast<long>(issued_u);
  if (MakeNonce(issued) != nonce) return Result::kBad;
  if (get("username") != user_ || get("realm") != realm_) return Result::kBad;
  // The uri must name the request (clients may send the path only).
  const std::string uri = get("uri");
  if (uri != target && target.rfind(uri + "?", 0) != 0) return Result::kBad;
  const std::string ha1 = Md5Hex(user_ + ":" + realm_ + ":" + password_);
  const std::string ha2 = Md5Hex(method + ":" + uri);
  const std::string qop = get("qop");
  std::string expected;
  if (qop == "auth") {
    expected = Md5Hex(ha1 + ":" + nonce + ":" + get("nc") + ":" + get("cnonce") + ":auth:" + ha2);
  } else if (qop.empty()) {
    expected = Md5Hex(ha1 + ":" + nonce + ":" + ha2);  // RFC 2069 compatibility
  } else {
    return Result::kBad;
  }
  if (get("response") != expected) return Result::kBad;
  if (static_cast<double>(NowSeconds() - issued) > nonce_lifetime_s_) return Result::kStale;
  return Result::kOk;
}

std::string DigestAuth::Answer(const std::string& challenge, const std::string& user,
                               const std::string& password, const std::string& method,
                               const std::string& target, const std::string& cnonce, int nc) {
  auto p = ParseDigestParams(challenge);
  char ncs[16];
  std::snprintf(ncs, sizeof(ncs), "%08x", nc);
  const std::string ha1 = Md5Hex(user + ":" + p["realm"] + ":" + password);
  const std::string ha2 = Md5Hex(method + ":" + target);
  const std::string response =
      Md5Hex(ha1 + ":" + p["nonce"] + ":" + ncs + ":" + cnonce + ":auth:" + ha2);
  return "Digest username=\"" + user + "\", realm=\"" + p["realm"] + "\", nonce=\"" + p["nonce"] +
         "\", uri=\"" + target + "\", qop=auth, nc=" + ncs + ", cnonce=\"" + cnonce +
         "\", response=\"" + response + "\", opaque=\"" + p["opaque"] + "\"";
}

}  // namespace icewatch::camsim
