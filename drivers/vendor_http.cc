#include "drivers/vendor_http.h"

#include <cstdlib>
#include <set>

namespace icewatch::drivers {

std::string VendorRequest(http::HttpClient& client, const http::HttpRequest& request,
                          const std::string& operation,
                          std::string (*describe)(const std::string& body)) {
  const http::HttpResponse r = client.Perform(request, operation);
  if (r.status >= 200 && r.status < 300) return r.body;
  std::string detail = request.method + " " + request.url + ": ";
  std::string described = describe != nullptr ? describe(r.body) : std::string();
  detail += described.empty() ? http::DescribeHttpError(r)
                              : "HTTP " + std::to_string(r.status) + ": " + described;
  const std::string code = "HTTP " + std::to_string(r.status);
  // Hikvision answers an operation it cannot do with 403 + ResponseStatus "notSupport".
  if (described.find("notSupport") != std::string::npos) {
    throw DriverError(ErrorKind::kUnsupported, client.camera_id(), operation, detail, code);
  }
  if (r.status == 401 || (r.status == 403 && described.empty())) {
    throw DriverError(ErrorKind::kAuth, client.camera_id(), operation,
                      "camera refused the credentials: " + detail, code);
  }
  if (r.status == 404 || r.status == 405 || r.status == 501) {
    throw DriverError(ErrorKind::kUnsupported, client.camera_id(), operation, detail, code);
  }
  throw DriverError(ErrorKind::kFault, client.camera_id(), operation, detail, code);
}

std::string PresetIdFor(const std::string& name, const std::vector<Preset>& presets) {
  std::string named;  // the last preset with this name, as listed
  std::set<int> used;
  for (const auto& p : presets) {
    if (p.name == name) named = p.token;
    used.insert(std::atoi(p.token.c_str()));
  }
  if (!named.empty()) return named;
  int next = 1;
  while (used.count(next) != 0) ++next;
  return std::to_string(next);
}

}  // namespace icewatch::drivers
