// The few hashes and encodings the auth schemes need (OpenSSL underneath).
#pragma once

#include <string>
#include <string_view>

namespace icewatch::camsim {

std::string Md5Hex(std::string_view data);   // lower-case hex
std::string Sha1Raw(std::string_view data);  // 20 raw bytes
std::string Base64Encode(std::string_view raw);
// Returns false on characters outside the Base64 alphabet or a bad length.
bool Base64Decode(std::string_view text, std::string* raw);
std::string RandomBytes(int n);

}  // namespace icewatch::camsim
