// WS-Security UsernameToken (OASIS UsernameToken Profile 1.0) as ONVIF uses it.
#pragma once

#include <string>
#include <string_view>

#include "drivers/ptz_driver.h"

namespace icewatch::drivers::onvif {

std::string Base64Encode(std::string_view bytes);
// Base64(SHA-1(nonce + created + password)); nonce is the raw bytes, created the exact text sent.
std::string PasswordDigest(std::string_view nonce, std::string_view created,
                           std::string_view password);
// "2026-12-13T18:22:07.123Z".
std::string FormatIsoUtc(Clock::time_point t);
std::string RandomNonce();  // 16 random bytes (OpenSSL RAND_bytes)

struct UsernameTokenInput {
  std::string user;
  std::string password;
  bool password_text = false;  // send the password in clear; only if the config asks for it
  std::string nonce;           // raw bytes
  Clock::time_point created;   // in the camera's clock (our clock + measured offset)
};

// The <wsse:Security> header element: a wsu:Timestamp and the UsernameToken, both carrying the
// same Created text (some cameras check one, some the other).
std::string BuildSecurityHeader(const UsernameTokenInput& input);

}  // namespace icewatch::drivers::onvif
