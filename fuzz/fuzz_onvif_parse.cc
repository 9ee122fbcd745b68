// libFuzzer target: every ONVIF SOAP reply parser on arbitrary bytes. A parser may reject input
// only with xml::ParseError; anything else (crash, other exception, sanitizer report) is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "drivers/onvif/onvif_parse.h"

namespace {
template <typename F>
void Try(F&& f) {
  try {
    f();
  } catch (const icewatch::drivers::xml::ParseError&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace icewatch::drivers::onvif;
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  Try([&] { ParseSoapFault(in); });
  Try([&] { ParseSystemDateAndTime(in); });
  Try([&] { ParseDeviceInformation(in); });
  Try([&] { ParseServices(in); });
  Try([&] { ParseCapabilities(in); });
  Try([&] { ParseProfiles(in); });
  Try([&] { ParseMediaUri(in); });
  Try([&] { ParseNodes(in); });
  Try([&] { ParseConfigurationOptions(in); });
  Try([&] { ParsePtzStatus(in); });
  Try([&] { ParsePresets(in); });
  Try([&] { ParseSetPresetToken(in); });
  ParseIsoUtc(in);
  return 0;
}
