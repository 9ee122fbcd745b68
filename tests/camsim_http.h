// Test helper: a small libcurl client (digest auth, timeouts) and SOAP request builders for
// exercising icewatch-camsim the way a camera client would.
#pragma once

#include <chrono>
#include <string>

namespace icewatch::testing {

struct HttpResult {
  int curl_code = 0;  // CURLcode; 0 = a reply arrived
  long status = 0;
  std::string body;
  std::string www_authenticate;
  double elapsed_s = 0.0;
};

struct HttpOptions {
  std::string user;  // HTTP digest when set
  std::string password;
  double timeout_s = 10.0;
};

HttpResult HttpRequest(const std::string& method, const std::string& url,
                       const std::string& body = {}, const HttpOptions& options = {});

// A SOAP 1.2 request for operation_xml (which declares its own namespace). With user set, a
// WS-Security UsernameToken PasswordDigest whose Created is now + created_offset_s.
std::string SoapRequestXml(const std::string& operation_xml, const std::string& user = {},
                           const std::string& password = {}, double created_offset_s = 0.0);

std::string PostSoap(const std::string& url, const std::string& operation_xml,
                     const std::string& user, const std::string& password, long* status,
                     double timeout_s = 10.0);

}  // namespace icewatch::testing
