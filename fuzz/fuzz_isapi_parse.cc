// libFuzzer target: the Hikvision ISAPI reply parsers (see fuzz_onvif_parse.cc for the rule).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "drivers/hikvision/isapi_parse.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace icewatch::drivers::hikvision;
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  try {
    const IsapiPosition p = ParseIsapiStatus(in);
    BuildIsapiAbsolute(p);
  } catch (const icewatch::drivers::xml::ParseError&) {
  }
  try {
    ParseIsapiPresets(in);
  } catch (const icewatch::drivers::xml::ParseError&) {
  }
  ParseIsapiResponseStatus(in);
  return 0;
}
