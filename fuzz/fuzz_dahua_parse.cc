// libFuzzer target: the Dahua CGI key=value reply parsers (see fuzz_onvif_parse.cc for the rule).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "drivers/dahua/dahua_parse.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace icewatch::drivers::dahua;
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  for (auto* parse : {+[](std::string_view s) { ParseDahuaStatus(s); },
                      +[](std::string_view s) { ParseDahuaPresets(s); },
                      +[](std::string_view s) { ParseDahuaOk(s); }}) {
    try {
      parse(in);
    } catch (const icewatch::drivers::xml::ParseError&) {
    }
  }
  return 0;
}
