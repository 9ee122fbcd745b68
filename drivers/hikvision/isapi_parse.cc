#include "drivers/hikvision/isapi_parse.h"

#include <cmath>
#include <cstdio>

namespace icewatch::drivers::hikvision {

using xml::Child;
using xml::ChildText;
using xml::ParseError;

namespace {
pugi::xml_node Root(std::string_view body, pugi::xml_document* doc, std::string_view expected) {
  xml::Load(body, doc, expected);
  pugi::xml_node root = doc->document_element();
  if (!xml::Is(root, expected)) {
    throw ParseError("ISAPI reply: expected root element " + std::string(expected) + ", got '" +
                     root.name() + "'");
  }
  return root;
}

}  // namespace

IsapiPosition ParseIsapiStatus(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node root = Root(body, &doc, "PTZStatus");
  pugi::xml_node abs = Child(root, "AbsoluteHigh");
  if (!abs) throw ParseError("PTZStatus: no AbsoluteHigh element");
  IsapiPosition p;
  p.elevation_deg =
      xml::RequireNumber(Child(abs, "elevation"), "PTZStatus/AbsoluteHigh/elevation") / 10.0;
  p.azimuth_deg =
      xml::RequireNumber(Child(abs, "azimuth"), "PTZStatus/AbsoluteHigh/azimuth") / 10.0;
  if (pugi::xml_node z = Child(abs, "absoluteZoom")) {
    p.zoom_ratio = xml::RequireNumber(z, "PTZStatus/AbsoluteHigh/absoluteZoom") / 10.0;
  }
  return p;
}

std::vector<IsapiPreset> ParseIsapiPresets(std::string_view body) {
  pugi::xml_document doc;
  pugi::xml_node root = Root(body, &doc, "PTZPresetList");
  std::vector<IsapiPreset> out;
  for (pugi::xml_node p = root.first_child(); p; p = p.next_sibling()) {
    if (!xml::Is(p, "PTZPreset")) continue;
    IsapiPreset preset{ChildText(p, "id"), ChildText(p, "presetName")};
    if (preset.id.empty()) throw ParseError("PTZPresetList/PTZPreset: no id");
    out.push_back(preset);
  }
  return out;
}

std::optional<IsapiResponseStatus> ParseIsapiResponseStatus(std::string_view body) {
  pugi::xml_document doc;
  if (!doc.load_buffer(body.data(), body.size())) return std::nullopt;
  pugi::xml_node root = doc.document_element();
  if (!xml::Is(root, "ResponseStatus")) return std::nullopt;
  IsapiResponseStatus s;
  s.status_code = static_cast<int>(xml::ToNumber(ChildText(root, "statusCode")).value_or(0));
  s.status_string = ChildText(root, "statusString");
  s.sub_status_code = ChildText(root, "subStatusCode");
  return s;
}

std::string BuildIsapiAbsolute(const IsapiPosition& position) {
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "<PTZData><AbsoluteHigh><elevation>%ld</elevation><azimuth>%ld</azimuth>"
                "<absoluteZoom>%ld</absoluteZoom></AbsoluteHigh></PTZData>",
                std::lround(position.elevation_deg * 10.0),
                std::lround(position.azimuth_deg * 10.0),
                std::lround(position.zoom_ratio.value_or(1.0) * 10.0));
  return buf;
}

std::string BuildIsapiPreset(const std::string& id, const std::string& name) {
  return "<PTZPreset><id>" + xml::Escape(id) + "</id><presetName>" + xml::Escape(name) +
         "</presetName></PTZPreset>";
}

}  // namespace icewatch::drivers::hikvision
