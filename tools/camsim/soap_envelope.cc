#include "tools/camsim/soap_envelope.h"

#include <cstring>
#include <utility>

namespace icewatch::camsim {

const char* LocalName(const char* qualified) {
  const char* colon = std::strchr(qualified, ':');
  return colon ? colon + 1 : qualified;
}

pugi::xml_node ChildByLocal(const pugi::xml_node& node, const char* local) {
  for (pugi::xml_node c : node.children()) {
    if (c.type() == pugi::node_element && std::strcmp(LocalName(c.name()), local) == 0) return c;
  }
  return {};
}

std::string ChildText(const pugi::xml_node& node, const char* local, const std::string& fallback) {
  const pugi::xml_node c = ChildByLocal(node, local);
  return c ? std::string(c.text().get()) : fallback;
}

namespace {

// The namespace URI bound to an element's prefix, searching the ancestors' xmlns attributes.
std::string NamespaceOf(const pugi::xml_node& element) {
  const std::string name = element.name();
  const size_t colon = name.find(':');
  const std::string attr = colon == std::string::npos ? "xmlns" : "xmlns:" + name.substr(0, colon);
  for (pugi::xml_node n = element; n; n = n.parent()) {
    if (pugi::xml_attribute a = n.attribute(attr.c_str())) return a.value();
  }
  return {};
}

}  // namespace

bool ParseSoapRequest(const std::string& text, SoapRequest* request, std::string* error) {
  const pugi::xml_parse_result r = request->doc.load_buffer(text.data(), text.size());
  if (!r) {
    *error = std::string("request is not well-formed XML: ") + r.description() + " at offset " +
             std::to_string(r.offset);
    return false;
  }
  const pugi::xml_node env = request->doc.document_element();
  if (std::strcmp(LocalName(env.name()), "Envelope") != 0) {
    *error = std::string("root element is <") + env.name() + ">, expected a SOAP Envelope";
    return false;
  }
  if (NamespaceOf(env) != kNsEnv) {
    *error = "Envelope namespace is '" + NamespaceOf(env) + "', expected SOAP 1.2 " + kNsEnv;
    return false;
  }
  request->header = ChildByLocal(env, "Header");
  request->body = ChildByLocal(env, "Body");
  if (!request->body) {
    *error = "Envelope has no Body";
    return false;
  }
  request->op = request->body.find_child(
      [](const pugi::xml_node& n) { return n.type() == pugi::node_element; });
  if (!request->op) {
    *error = "Body is empty";
    return false;
  }
  request->op_name = LocalName(request->op.name());
  request->op_ns = NamespaceOf(request->op);
  return true;
}

SoapFault::SoapFault(std::string code, std::string subcode, const std::string& reason,
                     int http_status)
    : std::runtime_error(reason),
      code_(std::move(code)),
      subcode_(std::move(subcode)),
      http_status_(http_status ? http_status : (code_ == "env:Sender" ? 400 : 500)) {}

std::string SoapEnvelope(const std::string& body_inner) {
  return std::string(
             "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
             "<env:Envelope xmlns:env=\"") +
         kNsEnv + "\" xmlns:tds=\"" + kNsDevice + "\" xmlns:trt=\"" + kNsMedia +
         "\" xmlns:tptz=\"" + kNsPtz + "\" xmlns:tt=\"" + kNsSchema + "\" xmlns:ter=\"" + kNsError +
         "\"><env:Body>" + body_inner + "</env:Body></env:Envelope>\n";
}

std::string SoapFaultEnvelope(const SoapFault& fault) {
  std::string sub;
  if (!fault.subcode().empty()) {
    sub = "<env:Subcode><env:Value>" + fault.subcode() + "</env:Value></env:Subcode>";
  }
  return SoapEnvelope("<env:Fault><env:Code><env:Value>" + fault.code() + "</env:Value>" + sub +
                      "</env:Code><env:Reason><env:Text xml:lang=\"en\">" +
                      XmlEscape(fault.what()) + "</env:Text></env:Reason></env:Fault>");
}

namespace {

void ReplaceAll(std::string* s, const std::string& from, const std::string& to) {
  for (size_t pos = 0; (pos = s->find(from, pos)) != std::string::npos; pos += to.size()) {
    s->replace(pos, from.size(), to);
  }
}

}  // namespace

std::string ApplyNamespaceFault(const std::string& xml, const std::string& mode) {
  std::string out = xml;
  if (mode == "renamed") {
    const std::pair<const char*, const char*> kMap[] = {{"env", "SOAP-ENV"}, {"tds", "ns1"},
                                                        {"trt", "ns2"},      {"tptz", "ns3"},
                                                        {"tt", "ns4"},       {"ter", "ns5"}};
    for (const auto& [from, to] : kMap) {
      const std::string f = from, t = to;
      ReplaceAll(&out, "<" + f + ":", "<" + t + ":");
      ReplaceAll(&out, "</" + f + ":", "</" + t + ":");
      ReplaceAll(&out, "xmlns:" + f + "=", "xmlns:" + t + "=");
      ReplaceAll(&out, ">" + f + ":", ">" + t + ":");  // QName values, e.g. fault codes
    }
  } else if (mode == "undeclared") {
    ReplaceAll(&out, "<tt:", "<tx:");
    ReplaceAll(&out, "</tt:", "</tx:");
  }
  return out;
}

std::string XmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace icewatch::camsim
