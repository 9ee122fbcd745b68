// The HTTP layer: cpp-httplib routes -> plain request structs -> validation -> ApiService.
// Every error leaves through one catch boundary that renders the errors.h table.
#pragma once

#include <memory>
#include <string>
#include <thread>

#include "daemon/api_service.h"

namespace httplib {
class Server;
}

namespace icewatch::daemon {

class RestServer {
 public:
  RestServer(ApiService* service, Metrics* metrics, std::string web_dir = {});
  ~RestServer();
  RestServer(const RestServer&) = delete;
  RestServer& operator=(const RestServer&) = delete;

  // Binds (port 0 = any free port) and starts serving on a thread; returns the bound port.
  // Throws std::runtime_error naming the address if it cannot bind.
  int Start(const std::string& bind, int port);
  void Stop();
  int port() const { return port_; }

 private:
  void Routes();

  ApiService* service_;
  Metrics* metrics_;
  std::string web_dir_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
};

// The OpenAPI 3.0 document served at /api/v1/openapi.json.
nlohmann::json OpenApiDocument();

}  // namespace icewatch::daemon
