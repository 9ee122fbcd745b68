#include "drivers/onvif/soap_client.h"

#include <utility>

#include "drivers/onvif/onvif_parse.h"
#include "drivers/onvif/wsse.h"

namespace icewatch::drivers::onvif {

namespace {
constexpr const char* kSoap12 = "http://www.w3.org/2003/05/soap-envelope";
constexpr const char* kSoap11 = "http://schemas.xmlsoap.org/soap/envelope/";

bool LooksLikeHtml(const http::HttpResponse& r) {
  if (r.content_type.find("html") != std::string::npos) return true;
  const auto start = r.body.find_first_not_of(" \t\r\n");
  if (start == std::string::npos) return false;
  const std::string head = r.body.substr(start, 15);
  return head.rfind("<!DOCTYPE", 0) == 0 || head.rfind("<html", 0) == 0 ||
         head.rfind("<HTML", 0) == 0 || head.rfind("<!doctype", 0) == 0;
}
}  // namespace

std::string BuildEnvelope(const std::string& security_header, const std::string& service_ns,
                          const std::string& operation, const std::string& inner_xml, bool soap11) {
  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?><s:Envelope xmlns:s=\"";
  out += soap11 ? kSoap11 : kSoap12;
  out += "\" xmlns:tt=\"";
  out += kNsSchema;
  out += "\"><s:Header>" + security_header + "</s:Header><s:Body><" + operation + " xmlns=\"" +
         service_ns + "\">" + inner_xml + "</" + operation + "></s:Body></s:Envelope>";
  return out;
}

SoapClient::SoapClient(http::HttpClient* http, SoapOptions options)
    : http_(http), options_(std::move(options)) {}

std::string SoapClient::Call(const std::string& xaddr, const std::string& service_ns,
                             const std::string& operation, const std::string& inner_xml,
                             bool authenticate) {
  if (soap11_.load()) return CallOnce(xaddr, service_ns, operation, inner_xml, authenticate, true);
  try {
    return CallOnce(xaddr, service_ns, operation, inner_xml, authenticate, false);
  } catch (const DriverError& e) {
    // Only a reply that suggests the camera did not understand SOAP 1.2 is worth a retry.
    const bool version_problem = e.kind() == ErrorKind::kMalformedReply ||
                                 (e.kind() == ErrorKind::kFault &&
                                  (e.fault_code().find("VersionMismatch") != std::string::npos ||
                                   e.detail().find("HTTP 415") != std::string::npos ||
                                   e.detail().find("HTTP 400") != std::string::npos));
    if (!options_.soap11_fallback || !version_problem) throw;
    std::string reply = CallOnce(xaddr, service_ns, operation, inner_xml, authenticate, true);
    soap11_ = true;
    return reply;
  }
}

std::string SoapClient::CallOnce(const std::string& xaddr, const std::string& service_ns,
                                 const std::string& operation, const std::string& inner_xml,
                                 bool authenticate, bool soap11) {
  const std::string& camera = http_->camera_id();
  std::string security;
  if (authenticate && !options_.user.empty()) {
    UsernameTokenInput token{options_.user, options_.password, options_.password_text,
                             RandomNonce(), Clock::now() + clock_offset()};
    security = BuildSecurityHeader(token);
  }
  http::HttpRequest request;
  request.method = "POST";
  request.url = xaddr;
  request.body = BuildEnvelope(security, service_ns, operation, inner_xml, soap11);
  const std::string action = service_ns + "/" + operation;
  if (soap11) {
    request.headers = {"Content-Type: text/xml; charset=utf-8", "SOAPAction: \"" + action + "\""};
  } else {
    request.headers = {"Content-Type: application/soap+xml; charset=utf-8; action=\"" + action +
                       "\""};
  }
  const http::HttpResponse response = http_->Perform(request, operation);

  // A fault may arrive with 400/500 (and some cameras send auth faults with 401).
  std::optional<SoapFault> fault;
  bool is_soap = false;
  if (!LooksLikeHtml(response) && !response.body.empty()) {
    try {
      fault = ParseSoapFault(response.body);
      is_soap = true;
    } catch (const xml::ParseError&) {
      is_soap = false;
    }
  }
  if (fault) {
    const std::string code = fault->subcode.empty() ? fault->code : fault->subcode;
    const std::string detail = "SOAP fault " + fault->code +
                               (fault->subcode.empty() ? "" : "/" + fault->subcode) + ": " +
                               fault->reason + " (HTTP " + std::to_string(response.status) + ")";
    throw DriverError(fault->IsAuth() ? ErrorKind::kAuth : ErrorKind::kFault, camera, operation,
                      detail, code);
  }
  if (response.status == 401 || response.status == 403) {
    throw DriverError(ErrorKind::kAuth, camera, operation,
                      "camera refused the credentials: " + http::DescribeHttpError(response) +
                          (response.www_authenticate.empty()
                               ? std::string()
                               : " (challenge: " + response.www_authenticate.substr(0, 80) + ")"));
  }
  if (response.status != 200) {
    throw DriverError(ErrorKind::kFault, camera, operation, http::DescribeHttpError(response),
                      "HTTP " + std::to_string(response.status));
  }
  if (!is_soap) {
    throw DriverError(ErrorKind::kMalformedReply, camera, operation,
                      "reply is not a SOAP envelope: " + http::DescribeHttpError(response));
  }
  return response.body;
}

}  // namespace icewatch::drivers::onvif
