// Shared HTTP plumbing for the vendor CGI drivers (ISAPI, Dahua): status code -> DriverError.
#pragma once

#include <string>

#include "drivers/http/http_client.h"

namespace icewatch::drivers {

// Performs the request; returns the body of a 2xx reply. 401 (403 without a vendor status) ->
// kAuth, a vendor "notSupport" status or 404/405/501 ->
// kUnsupported, other statuses -> kFault with `describe(body)` as the detail.
std::string VendorRequest(http::HttpClient& client, const http::HttpRequest& request,
                          const std::string& operation,
                          std::string (*describe)(const std::string& body) = nullptr);

}  // namespace icewatch::drivers
