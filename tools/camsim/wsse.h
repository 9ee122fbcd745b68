// WS-Security UsernameToken (OASIS Username Token Profile 1.0), server side.
// PasswordDigest = Base64(SHA1(nonce + created + password)), nonce Base64-decoded first.
#pragma once

#include <chrono>
#include <optional>
#include <pugixml.hpp>
#include <string>

namespace icewatch::camsim {

struct UsernameToken {
  std::string username;
  std::string password;  // as sent: the Base64 digest, or the clear text
  bool password_digest = true;
  std::string nonce_b64;
  std::string created;  // xs:dateTime as sent
};

// Finds Security/UsernameToken in a SOAP Header (by local names); nullopt if absent.
std::optional<UsernameToken> FindUsernameToken(const pugi::xml_node& header);

enum class WsseResult { kOk, kBadPassword, kStale, kMalformed };
const char* ToString(WsseResult r);

// device_now: the device clock (including injected skew); max_skew_s: allowed |Created - now|.
// PasswordText is accepted only when allow_text is set.
WsseResult CheckUsernameToken(const UsernameToken& token, const std::string& user,
                              const std::string& password,
                              std::chrono::system_clock::time_point device_now, double max_skew_s,
                              bool allow_text = false);

std::string PasswordDigest(const std::string& nonce_raw, const std::string& created,
                           const std::string& password);

// Parses "YYYY-MM-DDThh:mm:ss[.fff](Z|+hh:mm)"; nullopt on anything else.
std::optional<std::chrono::system_clock::time_point> ParseXsDateTime(const std::string& s);
std::string FormatXsDateTime(std::chrono::system_clock::time_point t);  // ...Z, milliseconds

}  // namespace icewatch::camsim
