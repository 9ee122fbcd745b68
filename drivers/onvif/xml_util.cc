#include "drivers/onvif/xml_util.h"

#include <cctype>
#include <cmath>
#include <cstdlib>

namespace icewatch::drivers::xml {

std::string_view LocalName(std::string_view qualified) {
  const auto colon = qualified.rfind(':');
  return colon == std::string_view::npos ? qualified : qualified.substr(colon + 1);
}

bool Is(const pugi::xml_node& node, std::string_view local) {
  return node.type() == pugi::node_element && LocalName(node.name()) == local;
}

pugi::xml_node Child(const pugi::xml_node& node, std::string_view local) {
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if (Is(c, local)) return c;
  }
  return {};
}

pugi::xml_node Descendant(const pugi::xml_node& node, std::string_view local) {
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if (Is(c, local)) return c;
    if (pugi::xml_node found = Descendant(c, local)) return found;
  }
  return {};
}

namespace {
std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}
}  // namespace

std::string Text(const pugi::xml_node& node) {
  if (!node) return {};
  return std::string(Trim(node.child_value()));
}

std::string ChildText(const pugi::xml_node& node, std::string_view local) {
  return Text(Child(node, local));
}

std::string Attr(const pugi::xml_node& node, std::string_view local) {
  for (pugi::xml_attribute a = node.first_attribute(); a; a = a.next_attribute()) {
    if (LocalName(a.name()) == local) return std::string(Trim(a.value()));
  }
  return {};
}

std::optional<double> ToNumber(std::string_view text) {
  const std::string s(Trim(text));
  if (s.empty() || s.size() > 64) return std::nullopt;
  char* end = nullptr;
  const double value = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

double RequireNumber(const pugi::xml_node& node, std::string_view what) {
  const std::string text = Text(node);
  const auto value = ToNumber(text);
  if (!value) {
    throw ParseError(std::string(what) + ": expected a number, got '" + text.substr(0, 40) + "'");
  }
  return *value;
}

void Load(std::string_view text, pugi::xml_document* doc, std::string_view what) {
  const pugi::xml_parse_result result =
      doc->load_buffer(text.data(), text.size(), pugi::parse_default, pugi::encoding_utf8);
  if (!result) {
    throw ParseError(std::string(what) + ": not well-formed XML: " + result.description() +
                     " at byte " + std::to_string(result.offset));
  }
}

std::string Escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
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
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace icewatch::drivers::xml
