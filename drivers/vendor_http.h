// Shared HTTP plumbing for the vendor CGI drivers (ISAPI, Dahua): status code -> DriverError.
#pragma once

#include <string>
#include <vector>

#include "drivers/http/http_client.h"
#include "drivers/ptz_driver.h"

namespace icewatch::drivers {

// Performs the request; returns the body of a 2xx reply. 401 (403 without a vendor status) ->
// kAuth, a vendor "notSupport" status or 404/405/501 ->
// kUnsupported, other statuses -> kFault with `describe(body)` as the detail.
std::string VendorRequest(http::HttpClient& client, const http::HttpRequest& request,
                          const std::string& operation,
                          std::string (*describe)(const std::string& body) = nullptr);

// The preset id to store name under: the id of a preset already named so, else the lowest
// free numeric id (vendors with numbered preset slots).
std::string PresetIdFor(const std::string& name, const std::vector<Preset>& presets);

}  // namespace icewatch::drivers
