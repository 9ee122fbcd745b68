// pugixml helpers that match by local name: cameras use every namespace prefix imaginable,
// sometimes undeclared ones, so the prefix is ignored throughout.
#pragma once

#include <optional>
#include <pugixml.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

namespace icewatch::drivers::xml {

// A reply that is not the XML we expect; the driver turns it into kMalformedReply.
class ParseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string_view LocalName(std::string_view qualified);
bool Is(const pugi::xml_node& node, std::string_view local);
pugi::xml_node Child(const pugi::xml_node& node, std::string_view local);
// Depth-first search below node (not node itself).
pugi::xml_node Descendant(const pugi::xml_node& node, std::string_view local);
std::string Text(const pugi::xml_node& node);  // trimmed child text, "" if none
std::string ChildText(const pugi::xml_node& node, std::string_view local);
std::string Attr(const pugi::xml_node& node, std::string_view local);
// Escapes text for an XML element or a double-quoted attribute.
std::string Escape(std::string_view text);
// Strict number parsing: the whole (trimmed) text must be a finite number.
std::optional<double> ToNumber(std::string_view text);
double RequireNumber(const pugi::xml_node& node, std::string_view what);

// Parses text into doc; throws ParseError with pugixml's reason and offset.
void Load(std::string_view text, pugi::xml_document* doc, std::string_view what);

}  // namespace icewatch::drivers::xml
