#include "daemon/camera_worker.h"

#include <malloc.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace icewatch::daemon {

namespace {
using std::chrono::milliseconds;
using SteadyClock = std::chrono::steady_clock;
constexpr auto kHealthInterval = std::chrono::seconds(5);

milliseconds Ms(double seconds) { return milliseconds(static_cast<long>(seconds * 1000.0)); }

// A stream delivers frames some time after the head saw them (encode, network, decode; more when
// the box is busy), so the first frame after the steady moment can still show the move. A frame
// counts as fresh once the next one shows the same view: mean absolute difference of 64x36 grey
// thumbnails (noise and ripples stay well under this; a move of a few pixels does not).
constexpr double kSameViewMaxDiff = 4.0;
constexpr int kMaxFreshFrameTries = 6;

cv::Mat1f Thumbnail(const cv::Mat& bgr) {
  cv::Mat grey, small;
  if (bgr.channels() == 3) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = bgr;
  }
  cv::resize(grey, small, cv::Size(64, 36), 0, 0, cv::INTER_AREA);
  cv::Mat1f out;
  small.convertTo(out, CV_32F);
  return out;
}

bool Same(const drivers::PtzPosition& a, const drivers::PtzPosition& b) {
  return std::abs(a.pan_deg - b.pan_deg) < 0.01 && std::abs(a.tilt_deg - b.tilt_deg) < 0.01 &&
         std::abs(a.zoom - b.zoom) < 0.001;
}
}  // namespace

CameraWorker::CameraWorker(CameraConfig config, std::unique_ptr<drivers::PtzDriver> ptz,
                           std::unique_ptr<drivers::FrameSource> frames, Metrics* metrics,
                           CameraEventSink events, std::string unavailable_reason)
    : config_(std::move(config)),
      ptz_(std::move(ptz)),
      frames_(std::move(frames)),
      metrics_(metrics),
      events_(std::move(events)) {
  view_.id = config_.id;
  view_.driver = config_.driver;
  view_.last_error = std::move(unavailable_reason);
  metrics_->Set("icewatch_camera_up", {{"camera", config_.id}}, 0);
  metrics_->Add("icewatch_camera_reconnects_total", {{"camera", config_.id}}, 0);
}

CameraWorker::~CameraWorker() { Stop(); }

void CameraWorker::Start() {
  if (frames_) {
    frames_->Start();
    streaming_ = true;
  }
  last_visit_ = SteadyClock::now();
  thread_ = std::thread([this] { Loop(); });
}

void CameraWorker::Stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (frames_) frames_->Stop();
}

std::future<StationCapture> CameraWorker::Visit(const std::string& station,
                                                const StationTarget& target, double speed,
                                                double dwell_s, const std::atomic<bool>* abort) {
  auto task = std::make_shared<std::packaged_task<StationCapture()>>(
      [this, station, target, speed, dwell_s, abort] {
        StationCapture c = DoVisit(station, target, speed, dwell_s, abort);
        last_visit_ = SteadyClock::now();  // the idle time before a pause counts from here
        return c;
      });
  std::future<StationCapture> result = task->get_future();
  {
    std::lock_guard lock(mutex_);
    if (stopping_) {
      StationCapture c;
      c.camera_id = config_.id;
      c.station = station;
      c.status = "aborted";
      std::promise<StationCapture> p;
      p.set_value(c);
      return p.get_future();
    }
    jobs_.push_back([task] { (*task)(); });
  }
  cv_.notify_all();
  return result;
}

CameraView CameraWorker::View() const {
  std::lock_guard lock(mutex_);
  CameraView v = view_;
  v.backoff_s = backoff_s_;
  return v;
}

void CameraWorker::Loop() {
  std::unique_lock lock(mutex_);
  while (true) {
    cv_.wait_until(lock, next_poll_, [this] { return stopping_ || !jobs_.empty(); });
    if (stopping_) break;
    if (!jobs_.empty()) {
      auto job = std::move(jobs_.front());
      jobs_.pop_front();
      lock.unlock();
      job();
      lock.lock();
      continue;
    }
    lock.unlock();
    PollHealth();
    lock.lock();
  }
  // Pending visits answer "aborted" (their futures must not hang).
  while (!jobs_.empty()) {
    auto job = std::move(jobs_.front());
    jobs_.pop_front();
    lock.unlock();
    job();
    lock.lock();
  }
}

void CameraWorker::RecordError(const std::string& operation, const std::exception& e) {
  const auto* de = dynamic_cast<const drivers::DriverError*>(&e);
  std::string kind = de ? drivers::ToString(de->kind()) : "error";
  bool was_online = false;
  {
    std::lock_guard lock(mutex_);
    was_online = view_.online;
    view_.online = false;
    view_.errors++;
    view_.last_error = operation + ": " + e.what();
  }
  connected_ = false;
  metrics_->Set("icewatch_camera_up", {{"camera", config_.id}}, 0);
  metrics_->Add("icewatch_camera_errors_total", {{"camera", config_.id}, {"kind", kind}});
  backoff_s_ = std::min(config_.timeouts.backoff_max_s, backoff_s_ <= 0 ? 1.0 : backoff_s_ * 2);
  next_poll_ = SteadyClock::now() + Ms(backoff_s_);
  spdlog::warn("[{}] {} failed ({}): {}; retry in {:.0f} s", config_.id, operation, kind, e.what(),
               backoff_s_);
  if (was_online && events_) {
    events_({Clock::now(), config_.id, "offline", operation + ": " + e.what()});
  }
}

void CameraWorker::RecordOnline(const drivers::PtzStatus& status) {
  bool was_online = false;
  {
    std::lock_guard lock(mutex_);
    was_online = view_.online;
    view_.online = true;
    view_.position = status.position;
    view_.move_status = drivers::ToString(status.move_status);
    view_.last_status_at = status.received_at;
    if (frames_) {
      auto h = frames_->Health();
      view_.last_frame_at = h.last_frame_at;
    }
  }
  backoff_s_ = 0;
  metrics_->Set("icewatch_camera_up", {{"camera", config_.id}}, 1);
  if (!was_online) {
    spdlog::info("[{}] online at pan {:.2f} tilt {:.2f} zoom {:.3f}", config_.id,
                 status.position.pan_deg, status.position.tilt_deg, status.position.zoom);
    if (events_) events_({Clock::now(), config_.id, "online", ""});
  }
}

bool CameraWorker::EnsureConnected() {
  if (!ptz_) return false;
  if (connected_) return true;
  bool reconnect = false;
  {
    std::lock_guard lock(mutex_);
    reconnect = view_.errors > 0;
  }
  try {
    ptz_->Connect();
    connected_ = true;
    if (!frames_ && frame_factory_) {
      try {
        frames_ = frame_factory_(*ptz_);
        if (frames_) {
          frames_->Start();
          streaming_ = true;
          last_visit_ = SteadyClock::now();
        } else {
          spdlog::warn("[{}] camera offers no stream: stations will have no frames", config_.id);
        }
      } catch (const std::exception& e) {
        spdlog::error("[{}] frame source: {}", config_.id, e.what());
      }
    }
    if (reconnect) {
      std::lock_guard lock(mutex_);
      view_.reconnects++;
      metrics_->Add("icewatch_camera_reconnects_total", {{"camera", config_.id}});
      spdlog::info("[{}] reconnected", config_.id);
      if (events_) events_({Clock::now(), config_.id, "reconnect", ""});
    }
    return true;
  } catch (const std::exception& e) {
    RecordError("Connect", e);
    return false;
  }
}

void CameraWorker::PollHealth() {
  next_poll_ = SteadyClock::now() + kHealthInterval;
  if (frames_ && streaming_ && SteadyClock::now() - last_visit_ > stream_idle_after_) {
    frames_->Stop();
    streaming_ = false;
    // The decoder's frames were freed on its own threads' heaps: hand them back to the system
    // (the patrol's malloc_trim ran before the pause).
    malloc_trim(0);
    spdlog::info("[{}] stream paused: no station for {} ms (resumed at the next visit)", config_.id,
                 stream_idle_after_.count());
  }
  if (!EnsureConnected()) {
    if (!ptz_) next_poll_ = SteadyClock::now() + std::chrono::hours(1);
    return;
  }
  try {
    RecordOnline(ptz_->GetStatus());
  } catch (const std::exception& e) {
    RecordError("GetStatus", e);
  }
}

bool CameraWorker::Sleep(milliseconds d, const std::atomic<bool>* abort) {
  auto until = SteadyClock::now() + d;
  std::unique_lock lock(mutex_);
  while (SteadyClock::now() < until) {
    if (stopping_ || (abort && abort->load())) return false;
    cv_.wait_until(lock, std::min(until, SteadyClock::now() + milliseconds(50)));
  }
  return !stopping_ && !(abort && abort->load());
}

StationCapture CameraWorker::DoVisit(const std::string& station, const StationTarget& target,
                                     double speed, double dwell_s, const std::atomic<bool>* abort) {
  StationCapture c;
  c.camera_id = config_.id;
  c.station = station;
  auto fail = [&](const char* status, const std::string& detail) {
    c.status = status;
    c.detail = detail;
    spdlog::warn("[{}] station {}: {}: {}", config_.id, station, status, detail);
    return c;
  };
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return fail("aborted", "daemon stopping");
  }
  if (abort && abort->load()) return fail("aborted", "patrol aborted");
  if (!EnsureConnected()) {
    std::lock_guard lock(mutex_);
    c.status = "camera_down";
    c.detail = view_.last_error;
    return c;
  }
  stream_restarted_ = false;
  if (frames_ && !streaming_) {
    // Reconnecting (RTSP setup, first keyframe) overlaps the move.
    frames_->Start();
    streaming_ = true;
    stream_restarted_ = true;
    spdlog::info("[{}] stream resumed for station {}", config_.id, station);
  }
  last_visit_ = SteadyClock::now();
  const char* op = "AbsoluteMove";
  const auto t_cmd = SteadyClock::now();
  const auto t_cmd_clock = Clock::now();  // the frames' clock
  // The stream's view before the move: frames that still show it are not the station's. Only
  // its thumbnail is kept, made once the move is under way (the 1080p frame would otherwise stay
  // resident through the move and the settle: 6 MB per camera).
  std::optional<drivers::Frame> pre_move_frame = frames_ ? frames_->Latest() : std::nullopt;
  cv::Mat1f pre_move;
  try {
    if (target.position) {
      ptz_->AbsoluteMove(*target.position, speed);
    } else {
      op = "GotoPreset";
      ptz_->GotoPreset(target.preset, speed);
    }
    if (pre_move_frame) {
      pre_move = Thumbnail(pre_move_frame->image);
      pre_move_frame.reset();
    }
    // Wait until idle and steady: idle now, and the reported position unchanged for steady_s,
    // counted from the first sample that showed it (not from the second one) even if the head
    // still reported MOVING then (a head settling reports its final position: the window
    // overlaps the settle instead of following it), and the last sample taken right when that
    // window closes rather than on the next poll tick.
    op = "GetStatus";
    const auto deadline = t_cmd + Ms(config_.timeouts.move_s);
    // Polls are cheap next to a move; every poll period is latency added to each station.
    const auto poll =
        std::clamp(Ms(config_.timeouts.steady_s / 3), milliseconds(20), milliseconds(50));
    const auto steady_for = Ms(config_.timeouts.steady_s);
    const bool has_status = ptz_->capabilities().move_status;
    std::optional<drivers::PtzPosition> last, first;
    bool idle_seen = false, same = false, moved = false;
    SteadyClock::time_point idle_at = t_cmd, same_since = t_cmd;
    while (true) {
      const auto sampled = SteadyClock::now();
      drivers::PtzStatus s = ptz_->GetStatus();
      RecordOnline(s);
      const bool idle = !has_status || s.move_status == drivers::MoveStatus::kIdle;
      if (idle && !idle_seen) {
        idle_seen = true;
        idle_at = sampled;
      }
      if (!first) first = s.position;
      moved = moved || !Same(*first, s.position);
      if (!same || !last || !Same(*last, s.position)) {
        same = true;
        same_since = sampled;
      }
      last = s.position;
      const auto now = SteadyClock::now();
      // Two samples steady_for apart (at least) showed the position, none other in between.
      if (idle && same && sampled - same_since >= steady_for) {
        c.steady_at = Clock::now();
        break;
      }
      if (now > deadline) {
        return fail("move_timeout",
                    "not idle and steady within " + std::to_string(config_.timeouts.move_s) + " s");
      }
      auto next = now + poll;
      if (same && idle) next = std::min(next, same_since + steady_for);
      const auto wait = std::chrono::duration_cast<milliseconds>(next - now) + milliseconds(1);
      if (!Sleep(wait, abort)) return fail("aborted", "during the move");
    }
    const auto t_steady = SteadyClock::now();
    if (dwell_s > 0 && !Sleep(Ms(dwell_s), abort)) return fail("aborted", "during the dwell");
    if (!frames_) return fail("no_frame", "camera has no frame source");
    // The newest frame decoded since the command (during the move or the settle) is the first
    // view the fresh frames are compared with: if the head has held still since, the first
    // frame after the steady moment already agrees with it.
    cv::Mat1f before;  // its thumbnail (the frame itself is not needed)
    if (auto f = frames_->Latest(); f && f->captured_at > t_cmd_clock) before = Thumbnail(f->image);
    // A stream that has not delivered its first frame yet (opened at connect, RTSP setup and
    // the first keyframe take seconds) also gets the connect timeout.
    const bool first_frame = stream_restarted_ || !frames_->Health().last_frame_at.has_value();
    const double wait_s = config_.timeouts.frame_s + (first_frame ? config_.timeouts.connect_s : 0);
    auto frame = frames_->FrameAfter(c.steady_at, Ms(wait_s));
    if (!frame) {
      auto h = frames_->Health();
      return fail("no_frame", "no frame newer than the steady moment within " +
                                  std::to_string(wait_s) + " s" +
                                  (h.last_error.empty() ? "" : " (" + h.last_error + ")"));
    }
    {
      // Wait for the stream to show the station's view (see kSameViewMaxDiff): a frame that
      // agrees with the one before it (the view holds still) and, when the view before the
      // move is known, differs from that one (not the old view, delivered late).
      // (A head that did not move, already at the station's pose, still shows the old view.)
      const cv::Mat1f old_view = moved ? pre_move : cv::Mat1f();
      const auto differs = [](const cv::Mat1f& a, const cv::Mat1f& b) {
        return cv::mean(cv::abs(a - b))[0] > kSameViewMaxDiff;
      };
      cv::Mat1f thumb = Thumbnail(frame->image);
      const auto is_new = [&] { return old_view.empty() || differs(thumb, old_view); };
      bool still = !before.empty() && !differs(before, thumb);
      bool accepted = still && is_new();
      for (int k = 0; k < kMaxFreshFrameTries && !accepted; ++k) {
        auto next = frames_->FrameAfter(frame->captured_at, Ms(config_.timeouts.frame_s));
        if (!next) break;
        cv::Mat1f next_thumb = Thumbnail(next->image);
        still = !differs(next_thumb, thumb);
        frame = std::move(next);
        thumb = std::move(next_thumb);
        accepted = still && is_new();
      }
      if (!still) {
        spdlog::warn(
            "[{}] station {}: the stream's view still changes after the head is steady; "
            "measuring the newest frame",
            config_.id, station);
      } else if (!accepted) {
        // A station at the pose of the one before (or a move too small to see) looks the same.
        spdlog::debug("[{}] station {}: the stream shows the view from before the move", config_.id,
                      station);
      }
    }
    c.frame = std::move(frame);
    const auto t_frame = SteadyClock::now();
    {
      std::lock_guard lock(mutex_);
      view_.last_frame_at = c.frame->captured_at;
    }
    op = "GetStatus";
    c.reported = ptz_->GetStatus().position;
    // The station timeline (bench/daemon_bench.cc --timeline prints these).
    auto ms = [](SteadyClock::duration d) {
      return std::chrono::duration<double, std::milli>(d).count();
    };
    spdlog::debug(
        "[{}] station {} timeline: move->idle {:.0f} ms, idle->steady {:.0f} ms, "
        "dwell+frame {:.0f} ms, readback {:.0f} ms, total {:.0f} ms",
        config_.id, station, ms(idle_at - t_cmd), ms(t_steady - idle_at), ms(t_frame - t_steady),
        ms(SteadyClock::now() - t_frame), ms(SteadyClock::now() - t_cmd));
    next_poll_ = SteadyClock::now() + kHealthInterval;
    return c;
  } catch (const std::exception& e) {
    RecordError(op, e);
    return fail("camera_down", std::string(op) + ": " + e.what());
  }
}

}  // namespace icewatch::daemon
