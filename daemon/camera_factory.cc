#include "daemon/camera_factory.h"

#include "daemon/fake_camera.h"
#include "drivers/registry.h"
#include "drivers/rtsp/rtsp_frame_source.h"

namespace icewatch::daemon {

namespace {
std::chrono::milliseconds Ms(double s) {
  return std::chrono::milliseconds(static_cast<long>(s * 1000));
}
}  // namespace

CameraIo MakeCameraIo(const CameraConfig& camera) {
  CameraIo io;
  try {
    if (camera.driver == "fake") {
      FakeCamera fake = MakeFakeCamera(camera.id, ParseFakeUrl(camera.url));
      io.ptz = std::move(fake.ptz);
      io.frames = std::move(fake.frames);
      return io;
    }
    if (camera.driver == "sim") {
      io.unavailable = "driver \"sim\" (in-process simulator) is not built into icewatchd";
      return io;
    }
    drivers::CameraConnection conn;
    conn.camera_id = camera.id;
    conn.driver = camera.driver;
    conn.url = camera.url;
    conn.user = camera.username;
    conn.password = ReadCameraPassword(camera);
    conn.options = camera.driver_options;
    if (!camera.profile.empty() && !conn.options.contains("profile")) conn.options["profile"] = camera.profile;
    if (!conn.options.contains("connect_timeout_ms")) conn.options["connect_timeout_ms"] = static_cast<long>(camera.timeouts.connect_s * 1000);
    if (!conn.options.contains("timeout_ms")) conn.options["timeout_ms"] = static_cast<long>(camera.timeouts.request_s * 1000);
    io.ptz = drivers::MakePtzDriver(conn);
    const std::string user = conn.user, password = conn.password, stream_url = camera.stream_url;
    const TimeoutsConfig timeouts = camera.timeouts;
    const std::string id = camera.id;
    io.frames_after_connect = [=](drivers::PtzDriver& ptz) -> std::unique_ptr<drivers::FrameSource> {
      std::string uri = stream_url.empty() ? ptz.StreamUri() : stream_url;
      if (uri.empty()) return nullptr;
      drivers::RtspOptions o;
      o.url = user.empty() ? uri : drivers::WithCredentials(uri, user, password);
      o.open_timeout = Ms(timeouts.connect_s);
      o.read_timeout = Ms(timeouts.frame_s);
      o.watch.frozen_after = Ms(timeouts.frozen_s);
      o.Check();
      return std::make_unique<drivers::RtspFrameSource>(id, o);
    };
  } catch (const std::exception& e) {
    io.ptz.reset();
    io.frames.reset();
    io.unavailable = e.what();
  }
  return io;
}

}  // namespace icewatch::daemon
