#include "tools/camsim/rtsp_server.h"

#include <gst/app/gstappsrc.h>
#include <gst/gst.h>
#include <gst/rtsp-server/rtsp-server.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstring>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace icewatch::camsim {

struct RtspService::Mount {
  CameraContext* camera = nullptr;
  int port = 0;
  GstRTSPServer* server = nullptr;
  std::mutex mutex;  // guards appsrc and last_frame
  GstElement* appsrc = nullptr;
  const void* media = nullptr;  // the media appsrc belongs to (identity only)
  cv::Mat last_frame;
  std::atomic<bool> unavailable{false};
  std::atomic<bool> stop{false};
  std::thread pusher;
  std::uint64_t frames_pushed = 0;
};

namespace {

using Mount = RtspService::Mount;

void OnUnprepared(GstRTSPMedia* media, gpointer user) {
  auto* m = static_cast<Mount*>(user);
  std::lock_guard lock(m->mutex);
  if (m->media != media) return;  // an older media, already replaced by a newer one
  if (m->appsrc) gst_object_unref(m->appsrc);
  m->appsrc = nullptr;
  m->media = nullptr;
  spdlog::info("{} RTSP media stopped", m->camera->id);
}

void OnMediaConfigure(GstRTSPMediaFactory*, GstRTSPMedia* media, gpointer user) {
  auto* m = static_cast<Mount*>(user);
  GstElement* element = gst_rtsp_media_get_element(media);
  GstElement* src = gst_bin_get_by_name_recurse_up(GST_BIN(element), "src");
  gst_object_unref(element);
  g_signal_connect(media, "unprepared", G_CALLBACK(OnUnprepared), m);
  std::lock_guard lock(m->mutex);
  if (m->appsrc) gst_object_unref(m->appsrc);
  m->appsrc = src;
  m->media = media;
  spdlog::info("{} RTSP media started", m->camera->id);
}

void OnClientConnected(GstRTSPServer*, GstRTSPClient* client, gpointer user) {
  auto* m = static_cast<Mount*>(user);
  if (m->unavailable) {
    spdlog::info("{} RTSP client refused (rebooting)", m->camera->id);
    gst_rtsp_client_close(client);
  }
}

GstRTSPFilterResult RemoveClient(GstRTSPServer*, GstRTSPClient*, gpointer) {
  return GST_RTSP_FILTER_REMOVE;
}

void PushLoop(Mount* m, int frame_rate) {
  const auto period = std::chrono::duration<double>(1.0 / frame_rate);
  auto next = std::chrono::steady_clock::now();
  const cv::Size size = m->camera->backend->frame_size();
  while (!m->stop) {
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
    const auto now = std::chrono::steady_clock::now();
    if (now - next > std::chrono::seconds(1)) next = now;  // fell behind: don't burst
    GstElement* src = nullptr;
    {
      std::lock_guard lock(m->mutex);
      if (m->appsrc) src = GST_ELEMENT(gst_object_ref(m->appsrc));
    }
    if (!src) continue;  // nobody watching: render nothing
    const CameraFaults f = m->camera->faults->Get();
    if (!f.rtsp_stall) {
      cv::Mat frame;
      {
        std::lock_guard lock(m->mutex);
        if (f.rtsp_frozen && !m->last_frame.empty()) frame = m->last_frame;
      }
      if (frame.empty()) {
        frame = m->camera->backend->Frame(m->camera->clock->Now());
        if (frame.size() != size) cv::resize(frame, frame, size);
        if (!frame.isContinuous()) frame = frame.clone();
        std::lock_guard lock(m->mutex);
        m->last_frame = frame;
      }
      const size_t bytes = frame.total() * frame.elemSize();
      GstBuffer* buffer = gst_buffer_new_allocate(nullptr, bytes, nullptr);
      gst_buffer_fill(buffer, 0, frame.data, bytes);
      GST_BUFFER_DURATION(buffer) = GST_SECOND / frame_rate;
      gst_app_src_push_buffer(GST_APP_SRC(src), buffer);  // takes the buffer
      ++m->frames_pushed;
    }
    gst_object_unref(src);
  }
}

}  // namespace

void RtspService::Options::Check() const {
  if (frame_rate < 1 || frame_rate > 60) {
    throw std::invalid_argument("rtsp frame_rate " + std::to_string(frame_rate) +
                                " is outside 1..60");
  }
  if (key_interval_frames < 1 || bitrate_kbps < 100) {
    throw std::invalid_argument("rtsp key_interval_frames must be >= 1 and bitrate_kbps >= 100");
  }
}

RtspService::RtspService(Options options) : options_(options) {
  options_.Check();
  gst_init(nullptr, nullptr);
}

RtspService::~RtspService() { Stop(); }

void RtspService::AddCamera(CameraContext* camera, int port) {
  auto m = std::make_unique<Mount>();
  m->camera = camera;
  m->port = port;
  mounts_.push_back(std::move(m));
}

void RtspService::Start() {
  auto* ctx = g_main_context_new();
  context_ = ctx;
  for (auto& m : mounts_) {
    const cv::Size size = m->camera->backend->frame_size();
    m->server = gst_rtsp_server_new();
    gst_rtsp_server_set_address(m->server, m->camera->host.c_str());
    gst_rtsp_server_set_service(m->server, std::to_string(m->port).c_str());
    GstRTSPMountPoints* mounts = gst_rtsp_server_get_mount_points(m->server);
    GstRTSPMediaFactory* factory = gst_rtsp_media_factory_new();
    const std::string launch =
        "( appsrc name=src is-live=true do-timestamp=true format=time "
        "caps=video/x-raw,format=BGR,width=" +
        std::to_string(size.width) + ",height=" + std::to_string(size.height) +
        ",framerate=" + std::to_string(options_.frame_rate) +
        "/1 ! queue max-size-buffers=2 leaky=downstream ! videoconvert ! video/x-raw,format=I420 "
        "! x264enc tune=zerolatency speed-preset=ultrafast threads=1 key-int-max=" +
        std::to_string(options_.key_interval_frames) +
        " bitrate=" + std::to_string(options_.bitrate_kbps) +
        " ! video/x-h264,profile=baseline ! rtph264pay name=pay0 pt=96 config-interval=1 )";
    gst_rtsp_media_factory_set_launch(factory, launch.c_str());
    gst_rtsp_media_factory_set_shared(factory, TRUE);
    g_signal_connect(factory, "media-configure", G_CALLBACK(OnMediaConfigure), m.get());
    gst_rtsp_mount_points_add_factory(mounts, ("/" + m->camera->id).c_str(), factory);
    g_object_unref(mounts);
    g_signal_connect(m->server, "client-connected", G_CALLBACK(OnClientConnected), m.get());
    if (gst_rtsp_server_attach(m->server, ctx) == 0) {
      throw std::runtime_error(m->camera->id + ": cannot bind RTSP port " + m->camera->host + ":" +
                               std::to_string(m->port));
    }
    m->camera->rtsp_port = gst_rtsp_server_get_bound_port(m->server);
    m->pusher = std::thread(PushLoop, m.get(), options_.frame_rate);
  }
  loop_ = g_main_loop_new(ctx, FALSE);
  running_ = true;
  loop_thread_ = std::thread([this] { g_main_loop_run(static_cast<GMainLoop*>(loop_)); });
}

void RtspService::DropSessions(const std::string& camera_id) {
  for (auto& m : mounts_) {
    if (m->camera->id == camera_id && m->server) {
      gst_rtsp_server_client_filter(m->server, RemoveClient, nullptr);
    }
  }
}

void RtspService::SetUnavailable(const std::string& camera_id, bool unavailable) {
  for (auto& m : mounts_) {
    if (m->camera->id == camera_id) m->unavailable = unavailable;
  }
}

void RtspService::Stop() {
  if (!running_.exchange(false)) return;
  for (auto& m : mounts_) {
    m->stop = true;
    if (m->pusher.joinable()) m->pusher.join();
    if (m->server) gst_rtsp_server_client_filter(m->server, RemoveClient, nullptr);
  }
  g_main_loop_quit(static_cast<GMainLoop*>(loop_));
  if (loop_thread_.joinable()) loop_thread_.join();
  for (auto& m : mounts_) {
    {
      std::lock_guard lock(m->mutex);
      if (m->appsrc) gst_object_unref(m->appsrc);
      m->appsrc = nullptr;
    }
    if (m->server) g_object_unref(m->server);
    m->server = nullptr;
  }
  g_main_loop_unref(static_cast<GMainLoop*>(loop_));
  g_main_context_unref(static_cast<GMainContext*>(context_));
}

}  // namespace icewatch::camsim
