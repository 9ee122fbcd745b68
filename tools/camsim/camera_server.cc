#include "tools/camsim/camera_server.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "tools/camsim/isapi.h"
#include "tools/camsim/onvif_services.h"
#include "tools/camsim/snapshot.h"
#include "tools/camsim/wsse.h"

namespace icewatch::camsim {
namespace {

constexpr const char* kRealm = "icewatch-camsim";

void SleepS(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

// Sends body through the faults that change how a reply looks or travels.
void SendReply(const CameraFaults& f, bool xml, int status, const std::string& content_type,
               std::string body, httplib::Response* res) {
  if (xml && !f.ns_mode.empty()) body = ApplyNamespaceFault(body, f.ns_mode);
  if (xml && f.malformed_xml) body = body.substr(0, body.size() / 2);
  res->status = status;
  if (f.slow_bytes_per_s <= 0) {
    res->set_content(body, content_type);
    return;
  }
  // Dribble: chunks every 50 ms (one byte at a time below 20 B/s).
  const double rate = f.slow_bytes_per_s;
  const size_t chunk = std::max<size_t>(1, static_cast<size_t>(rate / 20.0));
  const double pause_s = static_cast<double>(chunk) / rate;
  auto shared = std::make_shared<std::string>(std::move(body));
  res->set_content_provider(
      shared->size(), content_type,
      [shared, chunk, pause_s](size_t offset, size_t length, httplib::DataSink& sink) {
        const size_t n = std::min(chunk, length);
        if (!sink.write(shared->data() + offset, n)) return false;
        SleepS(pause_s);
        return true;
      });
}

}  // namespace

CameraServer::CameraServer(CameraContext* camera, RtspHooks rtsp)
    : camera_(camera), rtsp_(std::move(rtsp)), digest_(kRealm, camera->user, camera->password) {}

CameraServer::~CameraServer() { Stop(); }

void CameraServer::RegisterRoutes(httplib::Server* server) {
  auto handle = [this](const httplib::Request& req, httplib::Response& res) {
    const CameraFaults f = camera_->faults->Get();
    // Timeout: hold the request until the fault is switched off or the server stops.
    if (f.timeout) {
      while (camera_->faults->Get().timeout && !stopping_ && !rebooting_) SleepS(0.05);
      if (stopping_ || rebooting_) return;
    }
    const bool is_onvif = req.path.rfind("/onvif/", 0) == 0;
    const bool is_isapi = IsIsapiPath(req.path);
    const bool is_snapshot = req.path == kSnapshotPath;
    if (!is_onvif && !is_isapi && !is_snapshot) {
      SendReply(f, false, 404, "text/plain", "not found: " + req.path + "\n", &res);
      return;
    }
    if (f.http_500) {
      const std::string body =
          is_onvif ? SoapFaultEnvelope(SoapFault("env:Receiver", "ter:Action",
                                                 "injected fault: internal server error", 500))
                   : "injected fault: internal server error\n";
      SendReply(f, is_onvif, 500, is_onvif ? "application/soap+xml; charset=utf-8" : "text/plain",
                body, &res);
      return;
    }
    // HTTP digest, where sent; ONVIF may authenticate by WS-Security instead.
    const std::string authorization = req.get_header_value("Authorization");
    bool digest_ok = false;
    bool digest_stale = false;
    if (!authorization.empty()) {
      const DigestAuth::Result r = digest_.Check(authorization, req.method, req.target);
      digest_ok = r == DigestAuth::Result::kOk && !f.auth_fail;
      digest_stale = r == DigestAuth::Result::kStale;
    }
    auto unauthorized = [&](const std::string& why, bool soap) {
      res.set_header("WWW-Authenticate", digest_.Challenge(digest_stale));
      SendReply(f, soap, 401, soap ? "application/soap+xml; charset=utf-8" : "text/plain",
                soap ? SoapFaultEnvelope(SoapFault("env:Sender", "ter:NotAuthorized", why, 401))
                     : why + "\n",
                &res);
    };
    if (!is_onvif) {
      if (!digest_ok) {
        unauthorized(authorization.empty() ? "authentication required" : "digest rejected", false);
        return;
      }
      if (is_snapshot) {
        SendReply(f, false, 200, "image/jpeg",
                  EncodeJpeg(camera_->backend->Frame(camera_->clock->Now()), camera_->jpeg_quality),
                  &res);
        return;
      }
      const HttpReply r = HandleIsapi(*camera_, req.method, req.path, req.body);
      SendReply(f, r.content_type == "application/xml", r.status, r.content_type, r.body, &res);
      return;
    }
    const char* kSoapType = "application/soap+xml; charset=utf-8";
    SoapRequest request;
    std::string error;
    try {
      if (!ParseSoapRequest(req.body, &request, &error)) {
        // Without valid credentials, ask for them first: digest clients (curl) probe with an
        // empty body before sending the real one.
        if (!digest_ok && req.body.empty()) {
          unauthorized("credentials required", true);
          return;
        }
        throw SoapFault("env:Sender", "ter:WellFormed", error);
      }
      if (!IsUnauthenticatedOp(request) && !digest_ok) {
        const auto token = FindUsernameToken(request.header);
        if (!token) {
          unauthorized("operation " + request.op_name +
                           " needs WS-Security UsernameToken or HTTP digest credentials",
                       true);
          return;
        }
        WsseResult w = CheckUsernameToken(*token, camera_->user, camera_->password,
                                          camera_->DeviceNow(), camera_->max_wsse_skew_s);
        if (f.auth_fail && w == WsseResult::kOk) w = WsseResult::kBadPassword;
        if (w != WsseResult::kOk) {
          throw SoapFault("env:Sender", "ter:NotAuthorized",
                          std::string("WS-Security UsernameToken rejected: ") + ToString(w) +
                              " (device time " + FormatXsDateTime(camera_->DeviceNow()) +
                              ", Created " + token->created + ")");
        }
      }
      SendReply(f, true, 200, kSoapType, SoapEnvelope(HandleOnvifOp(*camera_, request)), &res);
      spdlog::info("{} ONVIF {} ok", camera_->id, request.op_name);
    } catch (const SoapFault& fault) {
      spdlog::info("{} ONVIF {} fault {} {}: {}", camera_->id, request.op_name, fault.code(),
                   fault.subcode(), fault.what());
      SendReply(f, true, fault.http_status(), kSoapType, SoapFaultEnvelope(fault), &res);
    } catch (const std::exception& e) {
      SendReply(f, true, 500, kSoapType, SoapFaultEnvelope(SoapFault("env:Receiver", "", e.what())),
                &res);
    }
  };
  server->Post(R"(/onvif/.*)", handle);
  server->Get(R"(/.*)", handle);
  server->Put(R"(/.*)", handle);
  server->Delete(R"(/.*)", handle);
  server->set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    spdlog::info("{} {} {} -> {}", camera_->id, req.method, req.target, res.status);
  });
}

void CameraServer::StartHttp() {
  auto server = std::make_unique<httplib::Server>();
  RegisterRoutes(server.get());
  server->set_read_timeout(10);
  if (camera_->http_port == 0) {
    camera_->http_port = server->bind_to_any_port(camera_->host);
    if (camera_->http_port <= 0) {
      throw std::runtime_error(camera_->id + ": cannot bind an HTTP port on " + camera_->host);
    }
  } else if (!server->bind_to_port(camera_->host.c_str(), camera_->http_port)) {
    throw std::runtime_error(camera_->id + ": cannot bind HTTP port " + camera_->host + ":" +
                             std::to_string(camera_->http_port));
  }
  httplib::Server* raw = server.get();
  std::lock_guard lock(http_mutex_);
  http_ = std::move(server);
  http_thread_ = std::thread([raw] { raw->listen_after_bind(); });
}

void CameraServer::Start(int http_port, int control_port) {
  camera_->http_port = http_port;
  StartHttp();
  control_ = std::make_unique<httplib::Server>();
  control_->Get("/control/faults", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(FaultsToJson(camera_->faults->Get()).dump() + "\n", "application/json");
  });
  control_->Post("/control/faults", [this](const httplib::Request& req, httplib::Response& res) {
    try {
      const nlohmann::json update = nlohmann::json::parse(req.body);
      ApplyFaults(update, "POST /control/faults: $");
      res.set_content(FaultsToJson(camera_->faults->Get()).dump() + "\n", "application/json");
    } catch (const std::exception& e) {
      res.status = 400;
      res.set_content(nlohmann::json{{"error", e.what()}}.dump() + "\n", "application/json");
    }
  });
  control_->Get("/control/status", [this](const httplib::Request&, httplib::Response& res) {
    const PtzState s = camera_->backend->StateAt(camera_->clock->Now());
    const nlohmann::json j = {{"id", camera_->id},
                              {"reported",
                               {{"pan_deg", s.reported.pan_deg},
                                {"tilt_deg", s.reported.tilt_deg},
                                {"zoom", s.reported.zoom}}},
                              {"moving", s.moving},
                              {"rebooting", rebooting_.load()},
                              {"device_time", FormatXsDateTime(camera_->DeviceNow())}};
    res.set_content(j.dump() + "\n", "application/json");
  });
  if (control_port == 0) {
    control_port_ = control_->bind_to_any_port(camera_->host);
  } else {
    control_port_ = control_->bind_to_port(camera_->host.c_str(), control_port) ? control_port : -1;
  }
  if (control_port_ <= 0) {
    throw std::runtime_error(camera_->id + ": cannot bind the control port " +
                             std::to_string(control_port));
  }
  control_thread_ = std::thread([this] { control_->listen_after_bind(); });
}

void CameraServer::ApplyFaults(const nlohmann::json& update, const std::string& context) {
  CameraFaults f = camera_->faults->Get();
  FaultActions actions;
  ApplyFaultsJson(update, context, &f, &actions);
  camera_->faults->Set(f);
  camera_->backend->SetNeverReach(f.never_reach);
  spdlog::info("{} faults now {}", camera_->id, FaultsToJson(f).dump());
  if (actions.rtsp_drop && rtsp_.drop_sessions) {
    spdlog::info("{} dropping RTSP sessions", camera_->id);
    rtsp_.drop_sessions();
  }
  if (actions.reboot && !rebooting_.exchange(true)) {
    if (reboot_thread_.joinable()) reboot_thread_.join();
    const double seconds = actions.reboot_s;
    reboot_thread_ = std::thread([this, seconds] { Reboot(seconds); });
  }
}

void CameraServer::Reboot(double seconds) {
  spdlog::info("{} rebooting for {} s", camera_->id, seconds);
  if (rtsp_.set_unavailable) rtsp_.set_unavailable(true);
  if (rtsp_.drop_sessions) rtsp_.drop_sessions();
  {
    std::lock_guard lock(http_mutex_);
    if (http_) http_->stop();
    if (http_thread_.joinable()) http_thread_.join();
    http_.reset();
  }
  camera_->backend->Reset(camera_->clock->Now());
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until && !stopping_) SleepS(0.05);
  if (!stopping_) {
    try {
      StartHttp();
    } catch (const std::exception& e) {
      spdlog::error("{} reboot: {}", camera_->id, e.what());
    }
  }
  if (rtsp_.set_unavailable) rtsp_.set_unavailable(false);
  rebooting_ = false;
  spdlog::info("{} back up after reboot", camera_->id);
}

void CameraServer::Stop() {
  stopping_ = true;
  if (reboot_thread_.joinable()) reboot_thread_.join();
  {
    std::lock_guard lock(http_mutex_);
    if (http_) http_->stop();
    if (http_thread_.joinable()) http_thread_.join();
    http_.reset();
  }
  if (control_) control_->stop();
  if (control_thread_.joinable()) control_thread_.join();
  control_.reset();
}

}  // namespace icewatch::camsim
