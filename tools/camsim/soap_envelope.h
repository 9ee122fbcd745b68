// SOAP 1.2 envelopes for camsim's ONVIF services: request parsing by local names (clients use
// any prefixes), response and fault building with the namespaces declared once on the envelope.
#pragma once

#include <pugixml.hpp>
#include <stdexcept>
#include <string>

namespace icewatch::camsim {

inline constexpr const char* kNsEnv = "http://www.w3.org/2003/05/soap-envelope";
inline constexpr const char* kNsDevice = "http://www.onvif.org/ver10/device/wsdl";
inline constexpr const char* kNsMedia = "http://www.onvif.org/ver10/media/wsdl";
inline constexpr const char* kNsPtz = "http://www.onvif.org/ver20/ptz/wsdl";
inline constexpr const char* kNsSchema = "http://www.onvif.org/ver10/schema";
inline constexpr const char* kNsError = "http://www.onvif.org/ver10/error";

struct SoapRequest {
  pugi::xml_document doc;
  pugi::xml_node header;  // may be empty
  pugi::xml_node body;
  pugi::xml_node op;    // first element child of Body
  std::string op_name;  // its local name, e.g. "GetStatus"
  std::string op_ns;    // its namespace URI, resolved from the in-scope declarations
};

// Returns false with *error set when text is not a SOAP envelope with a Body operation.
bool ParseSoapRequest(const std::string& text, SoapRequest* request, std::string* error);

// A fault the handlers throw; HTTP status per the SOAP 1.2 HTTP binding (Sender -> 400,
// Receiver -> 500) unless told otherwise.
class SoapFault : public std::runtime_error {
 public:
  SoapFault(std::string code, std::string subcode, const std::string& reason, int http_status = 0);
  const std::string& code() const { return code_; }        // "env:Sender" / "env:Receiver"
  const std::string& subcode() const { return subcode_; }  // "ter:NotAuthorized", ...
  int http_status() const { return http_status_; }

 private:
  std::string code_;
  std::string subcode_;
  int http_status_;
};

// The envelope around body_inner (which uses the prefixes tds trt tptz tt ter).
std::string SoapEnvelope(const std::string& body_inner);
std::string SoapFaultEnvelope(const SoapFault& fault);

// Injected namespace faults: "renamed" rewrites every prefix to an unusual but declared one;
// "undeclared" renames the prefixes of tt: elements without declaring the new prefix.
std::string ApplyNamespaceFault(const std::string& xml, const std::string& mode);

std::string XmlEscape(const std::string& s);
const char* LocalName(const char* qualified);
pugi::xml_node ChildByLocal(const pugi::xml_node& node, const char* local);
// Text of a child by local name path ("PanTilt" etc.), or fallback when absent.
std::string ChildText(const pugi::xml_node& node, const char* local, const std::string& fallback);

}  // namespace icewatch::camsim
