// HTTP digest access authentication, server side (RFC 7616 / RFC 2617): MD5, qop=auth.
// Nonces are self-validating (issue time + keyed hash), so no per-client state is kept;
// a nonce older than nonce_lifetime_s is answered with stale=true.
#pragma once

#include <chrono>
#include <map>
#include <string>

namespace icewatch::camsim {

// Parses the parameters of a "Digest k=v, k="v", ..." header value; empty on another scheme.
std::map<std::string, std::string> ParseDigestParams(const std::string& header);

class DigestAuth {
 public:
  enum class Result { kOk, kMissing, kBad, kStale };

  DigestAuth(std::string realm, std::string user, std::string password,
             double nonce_lifetime_s = 300.0);

  // The WWW-Authenticate header value for a 401.
  std::string Challenge(bool stale = false) const;
  // Checks an Authorization header for a request (method, request target as sent).
  Result Check(const std::string& authorization, const std::string& method,
               const std::string& target) const;

  // Client side, for tests: the Authorization header answering challenge.
  static std::string Answer(const std::string& challenge, const std::string& user,
                            const std::string& password, const std::string& method,
                            const std::string& target, const std::string& cnonce, int nc);

 private:
  std::string MakeNonce(long issued_s) const;

  std::string realm_;
  std::string user_;
  std::string password_;
  double nonce_lifetime_s_;
  std::string secret_;
};

}  // namespace icewatch::camsim
