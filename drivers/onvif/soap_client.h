// Sends ONVIF SOAP requests: envelope, WS-Security, HTTP digest (through HttpClient), fault
// mapping to DriverError, and the optional one-time SOAP 1.1 retry.
#pragma once

#include <atomic>
#include <chrono>
#include <string>

#include "drivers/http/http_client.h"

namespace icewatch::drivers::onvif {

struct SoapOptions {
  std::string user;
  std::string password;
  bool password_text = false;
  bool soap11_fallback = false;
};

class SoapClient {
 public:
  SoapClient(http::HttpClient* http, SoapOptions options);

  // camera clock - our clock, from GetSystemDateAndTime; used for WS-Security Created.
  void SetClockOffset(std::chrono::milliseconds offset) { clock_offset_ms_ = offset.count(); }
  std::chrono::milliseconds clock_offset() const {
    return std::chrono::milliseconds(clock_offset_ms_.load());
  }

  // Posts <operation xmlns=service_ns>inner_xml</operation> to xaddr and returns the reply body
  // (HTTP 200, no fault). Throws DriverError: kAuth (401, auth faults), kFault (other faults,
  // code and reason carried), kMalformedReply (not SOAP), kUnreachable/kTimeout (transport).
  std::string Call(const std::string& xaddr, const std::string& service_ns,
                   const std::string& operation, const std::string& inner_xml,
                   bool authenticate = true);

  bool using_soap11() const { return soap11_.load(); }

 private:
  std::string CallOnce(const std::string& xaddr, const std::string& service_ns,
                       const std::string& operation, const std::string& inner_xml,
                       bool authenticate, bool soap11);

  http::HttpClient* http_;
  SoapOptions options_;
  std::atomic<long long> clock_offset_ms_{0};
  std::atomic<bool> soap11_{false};
};

// The request envelope (exposed for tests).
std::string BuildEnvelope(const std::string& security_header, const std::string& service_ns,
                          const std::string& operation, const std::string& inner_xml, bool soap11);

}  // namespace icewatch::drivers::onvif
