// icewatch probe: the first thing an installer runs against a new camera. Connects through the
// driver registry and reports device info, profiles, stream/snapshot URIs, position spaces, the
// current PTZ status and a test frame; a failure names the step and the likely cause.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>

#include "drivers/describable.h"
#include "drivers/http/http_client.h"
#include "drivers/onvif/onvif_driver.h"
#include "drivers/onvif/wsse.h"
#include "drivers/registry.h"
#include "drivers/rtsp/rtsp_frame_source.h"
#include "drivers/snapshot/snapshot_frame_source.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {
namespace {

using tools::UsageError;

constexpr const char* kHelp =
    R"(usage: icewatch probe --driver onvif|hikvision|dahua --url URL --user U --password-file F
                     [--options JSON] [--timeout-ms N] [--frame auto|snapshot|rtsp|none] [--json]
       icewatch probe --list-drivers [--json]

Connects to one camera and reports what the daemon would use: device information, media
profiles, stream and snapshot URIs, PTZ position spaces, the current pan/tilt/zoom and the size
of one test frame. --url is the ONVIF device service URL (http://host[:port][/onvif/device_service])
or the camera's http://host[:port] for hikvision/dahua. --options takes the camera's driver
options as in the daemon config (e.g. '{"pan_range_deg": [-170, 170]}').
Exit 0 when every step worked; 1 when a step failed (the message names the step and why);
2 on bad arguments.
)";

std::string ReadPasswordFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError("--password-file: cannot read '" + path + "'");
  std::stringstream s;
  s << in.rdbuf();
  std::string pw = s.str();
  while (!pw.empty() && (pw.back() == '\n' || pw.back() == '\r')) pw.pop_back();
  return pw;
}

nlohmann::json CapabilitiesJson(const drivers::Capabilities& c) {
  return {{"absolute_move", c.absolute_move},
          {"relative_move", c.relative_move},
          {"continuous_move", c.continuous_move},
          {"presets", c.presets},
          {"move_status", c.move_status},
          {"position_readback", c.position_readback},
          {"device_time", c.device_time},
          {"snapshot", c.snapshot},
          {"stream", c.stream}};
}

int ListDriversCommand(bool json) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& d : drivers::ListDrivers()) {
    out.push_back({{"name", d.name},
                   {"description", d.description},
                   {"capabilities", CapabilitiesJson(d.capabilities)}});
  }
  if (json) {
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }
  for (const auto& d : out) {
    std::string caps;
    for (const auto& [k, v] : d["capabilities"].items()) {
      if (v.get<bool>()) caps += (caps.empty() ? "" : ",") + k;
    }
    std::printf("%-10s %s\n           capabilities: %s\n", d["name"].get<std::string>().c_str(),
                d["description"].get<std::string>().c_str(), caps.c_str());
  }
  return 0;
}

// Turns a driver error into an installer's diagnosis.
std::string Diagnose(const drivers::DriverError& e, const drivers::PtzDriver& driver) {
  using drivers::ErrorKind;
  switch (e.kind()) {
    case ErrorKind::kUnreachable:
      return "camera unreachable: check the address, port, cabling and firewall";
    case ErrorKind::kTimeout:
      return "no answer in time: the camera is overloaded, rebooting or the port is wrong";
    case ErrorKind::kAuth: {
      std::string why = "wrong user or password (the camera refused the credentials)";
      if (const auto* onvif = dynamic_cast<const drivers::onvif::OnvifDriver*>(&driver)) {
        const auto offset = onvif->clock_offset().count();
        why += "; camera clock differs from ours by " + std::to_string(offset) + " ms";
        if (std::abs(offset) > 5000) {
          why += " (clock skew: WS-Security uses the camera's clock, but set NTP on the camera)";
        }
      }
      return why;
    }
    case ErrorKind::kFault:
      return "the camera answered with an error";
    case ErrorKind::kUnsupported:
      return "unsupported by this camera or driver";
    case ErrorKind::kMalformedReply:
      return "the camera's reply could not be understood";
  }
  return "failed";
}

}  // namespace

int RunProbe(const Argv& argv) {
  const tools::Args args(argv, {"json", "list-drivers"});
  if (args.HelpRequested()) {
    std::printf("%s", kHelp);
    return 0;
  }
  const bool json = args.Flag("json");
  if (args.Flag("list-drivers")) {
    args.RejectUnknown({"json", "list-drivers"});
    return ListDriversCommand(json);
  }
  drivers::CameraConnection c;
  c.camera_id = args.Str("camera-id", "probe");
  c.driver = args.Str("driver");
  c.url = args.Str("url");
  c.user = args.Str("user", "");
  if (auto f = args.OptStr("password-file")) c.password = ReadPasswordFile(*f);
  if (auto o = args.OptStr("options")) {
    try {
      c.options = nlohmann::json::parse(*o);
    } catch (const nlohmann::json::exception& e) {
      throw UsageError(std::string("--options: not valid JSON: ") + e.what());
    }
  }
  const long timeout_ms = args.Int("timeout-ms", 5000);
  if (timeout_ms <= 0) throw UsageError("--timeout-ms: must be > 0");
  if (!c.options.is_object()) throw UsageError("--options: must be a JSON object");
  if (!c.options.contains("timeout_ms")) c.options["timeout_ms"] = timeout_ms;
  if (!c.options.contains("connect_timeout_ms")) {
    c.options["connect_timeout_ms"] = std::min<long>(timeout_ms, 3000);
  }
  const std::string frame_mode = args.Str("frame", "auto");
  if (frame_mode != "auto" && frame_mode != "snapshot" && frame_mode != "rtsp" &&
      frame_mode != "none") {
    throw UsageError("--frame: expected auto|snapshot|rtsp|none, got '" + frame_mode + "'");
  }
  args.RejectUnknown({"json", "list-drivers", "camera-id", "driver", "url", "user", "password-file",
                      "options", "timeout-ms", "frame"});
  // Logs go to stderr: stdout carries the report.
  spdlog::set_default_logger(spdlog::stderr_color_mt("probe"));
  spdlog::set_level(json ? spdlog::level::err : spdlog::level::warn);

  std::unique_ptr<drivers::PtzDriver> driver;
  try {
    driver = drivers::MakePtzDriver(c);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }

  nlohmann::json report = {{"camera_id", c.camera_id}, {"driver", c.driver}, {"url", c.url}};
  report["steps"] = nlohmann::json::array();
  bool ok = true;
  auto step = [&](const std::string& name, auto&& body) -> bool {
    nlohmann::json s = {{"step", name}};
    try {
      s["result"] = body();
      s["ok"] = true;
    } catch (const drivers::DriverError& e) {
      s["ok"] = false;
      s["error"] = {{"kind", drivers::ToString(e.kind())},
                    {"operation", e.operation()},
                    {"detail", e.detail()},
                    {"fault_code", e.fault_code()},
                    {"diagnosis", Diagnose(e, *driver)}};
    } catch (const std::exception& e) {
      s["ok"] = false;
      s["error"] = {{"kind", "error"}, {"detail", e.what()}, {"diagnosis", "failed"}};
    }
    if (!json) {
      if (s["ok"].get<bool>()) {
        std::printf("ok    %-12s %s\n", name.c_str(), s["result"].dump().c_str());
      } else {
        std::printf("FAIL  %-12s %s: %s\n      %s\n", name.c_str(),
                    s["error"]["kind"].get<std::string>().c_str(),
                    s["error"]["diagnosis"].get<std::string>().c_str(),
                    s["error"]["detail"].get<std::string>().c_str());
      }
    }
    const bool passed = s["ok"].get<bool>();
    report["steps"].push_back(std::move(s));
    ok = ok && passed;
    return passed;
  };

  if (step("connect", [&] {
        driver->Connect();
        return nlohmann::json("connected");
      })) {
    step("device", [&] {
      auto* d = dynamic_cast<drivers::Describable*>(driver.get());
      return d != nullptr ? d->Describe() : nlohmann::json::object();
    });
    step("status", [&] {
      const auto s = driver->GetStatus();
      nlohmann::json j = {{"pan_deg", s.position.pan_deg},
                          {"tilt_deg", s.position.tilt_deg},
                          {"zoom", s.position.zoom},
                          {"move_status", drivers::ToString(s.move_status)}};
      if (s.device_time) j["device_time"] = drivers::onvif::FormatIsoUtc(*s.device_time);
      return j;
    });
    std::string stream, snapshot;
    step("stream_uri", [&] { return nlohmann::json(stream = driver->StreamUri()); });
    step("snapshot_uri", [&] { return nlohmann::json(snapshot = driver->SnapshotUri()); });
    if (frame_mode != "none") {
      step("frame", [&]() -> nlohmann::json {
        std::string error;
        if ((frame_mode == "auto" || frame_mode == "snapshot") && !snapshot.empty()) {
          try {
            drivers::http::HttpOptions h;
            h.user = c.user;
            h.password = c.password;
            h.total_timeout = std::chrono::milliseconds(timeout_ms);
            h.connect_timeout = std::chrono::milliseconds(std::min<long>(timeout_ms, 3000));
            drivers::http::HttpClient client(c.camera_id, h);
            const cv::Mat image = drivers::FetchSnapshot(client, snapshot);
            return {{"source", "snapshot"}, {"width", image.cols}, {"height", image.rows}};
          } catch (const drivers::DriverError& e) {
            if (frame_mode == "snapshot") throw;
            error = std::string("snapshot: ") + e.what() + "; ";
          }
        }
        if (stream.empty()) {
          throw drivers::DriverError(drivers::ErrorKind::kUnsupported, c.camera_id, "frame",
                                     error + "no stream URI");
        }
        setenv("OPENCV_FFMPEG_CAPTURE_OPTIONS",
               "rtsp_transport;tcp|analyzeduration;1000000|probesize;500000", 0);
        cv::VideoCapture cap;
        const std::vector<int> params = {
            cv::CAP_PROP_OPEN_TIMEOUT_MSEC, static_cast<int>(timeout_ms),
            cv::CAP_PROP_READ_TIMEOUT_MSEC, static_cast<int>(timeout_ms)};
        cv::Mat frame;
        if (!cap.open(drivers::WithCredentials(stream, c.user, c.password), cv::CAP_FFMPEG,
                      params) ||
            !cap.read(frame) || frame.empty()) {
          throw drivers::DriverError(drivers::ErrorKind::kUnreachable, c.camera_id, "frame",
                                     error + "no frame from " + drivers::RedactUrl(stream));
        }
        return {{"source", "rtsp"}, {"width", frame.cols}, {"height", frame.rows}};
      });
    }
  }
  report["ok"] = ok;
  if (json) std::printf("%s\n", report.dump(2).c_str());
  return ok ? 0 : 1;
}

}  // namespace icewatch::cli
