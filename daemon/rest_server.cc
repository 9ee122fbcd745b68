#include "daemon/rest_server.h"

#include <fstream>
#include <sstream>

#include <httplib.h>
#include <spdlog/spdlog.h>

namespace icewatch::daemon {

namespace {

using Json = nlohmann::json;

void SendError(httplib::Response& res, ErrorCode code, const std::string& detail) {
  res.status = Info(code).http_status;
  res.set_content(ErrorBody(code, detail).dump(), "application/json");
}

void SendJson(httplib::Response& res, const Json& body) {
  res.status = 200;
  res.set_content(body.dump(), "application/json");
}

// The one catch boundary: everything below throws, this renders.
template <typename F>
void Handle(httplib::Response& res, F&& f) {
  try {
    f();
  } catch (const ApiError& e) {
    SendError(res, e.code(), e.detail());
  } catch (const std::exception& e) {
    spdlog::error("api: internal error: {}", e.what());
    SendError(res, ErrorCode::kInternal, "see the daemon log");
  }
}

std::optional<std::string> Param(const httplib::Request& req, const char* name) {
  if (!req.has_param(name)) return std::nullopt;
  return req.get_param_value(name);
}

std::optional<std::string> Header(const httplib::Request& req, const char* name) {
  if (!req.has_header(name)) return std::nullopt;
  return req.get_header_value(name);
}

}  // namespace

RestServer::RestServer(ApiService* service, Metrics* metrics, std::string web_dir)
    : service_(service),
      metrics_(metrics),
      web_dir_(std::move(web_dir)),
      server_(std::make_unique<httplib::Server>()) {
  Routes();
}

RestServer::~RestServer() { Stop(); }

void RestServer::Routes() {
  httplib::Server& s = *server_;
  // Headers and body go out in separate writes: without TCP_NODELAY, Nagle + the client's
  // delayed ACK add ~40 ms to every keep-alive response (measured: p50 42 ms on loopback).
  s.set_tcp_nodelay(true);
  // The default closes a keep-alive connection after 5 requests, so clients reconnect all the
  // time; a burst of reconnects can overflow the library's fixed listen backlog of 5 and a
  // dropped SYN is retried after 1 s (the likely cause of the ~1 s p99 daemon_bench saw in some
  // runs at 1000 req/s; none in 3 runs since).
  s.set_keep_alive_max_count(100000);
  s.Get("/api/v1/ice/latest", [this](const httplib::Request&, httplib::Response& res) {
    Handle(res, [&] { SendJson(res, service_->Latest()); });
  });
  s.Get("/api/v1/ice", [this](const httplib::Request& req, httplib::Response& res) {
    Handle(res, [&] {
      for (const auto& [key, value] : req.params) {
        if (key != "from" && key != "to" && key != "limit") {
          throw ApiError(ErrorCode::kBadParameter,
                         key + ": unknown parameter (expected from, to, limit)");
        }
      }
      RawHistoryQuery raw{Param(req, "from"), Param(req, "to"), Param(req, "limit")};
      SendJson(res, service_->History(ValidateHistoryQuery(raw)));
    });
  });
  s.Get(R"(/api/v1/ice/([^/]+)/boundary\.geojson)",
        [this](const httplib::Request& req, httplib::Response& res) {
          Handle(res, [&] {
            std::int64_t id = ValidateId(req.matches[1], "id");
            res.set_content(service_->BoundaryGeoJson(id), "application/geo+json");
          });
        });
  s.Get("/api/v1/cameras", [this](const httplib::Request&, httplib::Response& res) {
    Handle(res, [&] { SendJson(res, service_->Cameras()); });
  });
  s.Get("/api/v1/patrols", [this](const httplib::Request&, httplib::Response& res) {
    Handle(res, [&] { SendJson(res, service_->Patrols()); });
  });
  s.Post(R"(/api/v1/patrols/([^/]+)/run)",
         [this](const httplib::Request& req, httplib::Response& res) {
           Handle(res, [&] {
             service_->Authorize(Header(req, "Authorization"));
             SendJson(res, service_->RunPatrol(req.matches[1]));
             res.status = 202;
           });
         });
  s.Get("/api/v1/references", [this](const httplib::Request&, httplib::Response& res) {
    Handle(res, [&] { SendJson(res, service_->References()); });
  });
  s.Delete("/api/v1/references", [this](const httplib::Request& req, httplib::Response& res) {
    Handle(res, [&] {
      service_->Authorize(Header(req, "Authorization"));
      SendJson(res, service_->ForgetReferences());
    });
  });
  s.Post("/api/v1/references/open-water",
         [this](const httplib::Request& req, httplib::Response& res) {
           Handle(res, [&] {
             service_->Authorize(Header(req, "Authorization"));
             SendJson(res, service_->DeclareOpenWater(ValidateOpenWaterRequest(req.body)));
             res.status = 202;
           });
         });
  s.Delete("/api/v1/references/open-water",
           [this](const httplib::Request& req, httplib::Response& res) {
             Handle(res, [&] {
               service_->Authorize(Header(req, "Authorization"));
               SendJson(res, service_->ForgetOpenWater());
             });
           });
  s.Get(R"(/api/v1/observations/([^/]+)/overlay\.jpg)",
        [this](const httplib::Request& req, httplib::Response& res) {
          Handle(res, [&] {
            std::string path = service_->OverlayPath(ValidateId(req.matches[1], "id"));
            std::ifstream in(path, std::ios::binary);
            std::stringstream data;
            data << in.rdbuf();
            res.set_content(data.str(), "image/jpeg");
          });
        });
  s.Get("/api/v1/openapi.json", [](const httplib::Request&, httplib::Response& res) {
    static const std::string doc = OpenApiDocument().dump(1);
    res.set_content(doc, "application/json");
  });
  s.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(R"({"status":"alive"})", "application/json");
  });
  s.Get("/readyz", [this](const httplib::Request&, httplib::Response& res) {
    Handle(res, [&] {
      bool ready = false;
      Json body = service_->Ready(&ready);
      res.status = ready ? 200 : 503;
      res.set_content(body.dump(), "application/json");
    });
  });
  s.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(service_->MetricsText(), "text/plain; version=0.0.4");
  });
  if (!web_dir_.empty()) s.set_mount_point("/", web_dir_);
  // Unrouted paths and methods get the table's JSON error, not httplib's empty body.
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404) {
      SendError(res, ErrorCode::kNotFound, req.method + " " + req.path);
    }
  });
  s.set_logger([this](const httplib::Request&, const httplib::Response& res) {
    metrics_->Add("icewatch_http_requests_total", {{"code", std::to_string(res.status)}});
  });
}

int RestServer::Start(const std::string& bind, int port) {
  if (port == 0) {
    port_ = server_->bind_to_any_port(bind);
    if (port_ <= 0) throw std::runtime_error("api: cannot bind " + bind + " (any port)");
  } else {
    if (!server_->bind_to_port(bind, port)) {
      throw std::runtime_error("api: cannot bind " + bind + ":" + std::to_string(port) +
                               " (in use, or not an address of this host)");
    }
    port_ = port;
  }
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  return port_;
}

void RestServer::Stop() {
  if (thread_.joinable()) {
    server_->stop();
    thread_.join();
  }
}

}  // namespace icewatch::daemon
