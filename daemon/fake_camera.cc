#include "daemon/fake_camera.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace icewatch::daemon {

FakeCameraOptions ParseFakeUrl(const std::string& url) {
  FakeCameraOptions o;
  auto q = url.find('?');
  if (q == std::string::npos) return o;
  std::stringstream in(url.substr(q + 1));
  std::string kv;
  auto bad = [&url](const std::string& first, const std::string& second) {
    std::string m = "fake camera url ";
    m.append(url).append(": ").append(first).append(second);
    return std::invalid_argument(m);
  };
  while (std::getline(in, kv, '&')) {
    auto eq = kv.find('=');
    std::string key = kv.substr(0, eq);
    int value = 0;
    try {
      value = std::stoi(eq == std::string::npos ? "" : kv.substr(eq + 1));
    } catch (const std::exception&) {
      throw bad(key, " needs an integer");
    }
    if (key == "move_ms")
      o.move_ms = value;
    else if (key == "settle_ms")
      o.settle_ms = value;
    else if (key == "width")
      o.width = value;
    else if (key == "height")
      o.height = value;
    else if (key == "fail_after_moves")
      o.fail_after_moves = value;
    else
      throw bad("unknown option ", key);
  }
  return o;
}

class FakeCameraState {
 public:
  FakeCameraState(std::string id, FakeCameraOptions o) : id_(std::move(id)), o_(o) {}

  void Check(const char* op) {
    std::lock_guard lock(mu_);
    if (o_.fail_after_moves >= 0 && moves_ > o_.fail_after_moves) {
      throw drivers::DriverError(drivers::ErrorKind::kUnreachable, id_, op, "fake camera is down");
    }
  }
  void Move(const drivers::PtzPosition& p) {
    Check("AbsoluteMove");
    std::lock_guard lock(mu_);
    ++moves_;
    from_ = Current();
    target_ = p;
    move_start_ = drivers::Clock::now();
  }
  drivers::PtzStatus Status() {
    Check("GetStatus");
    std::lock_guard lock(mu_);
    drivers::PtzStatus s;
    s.position = Current();
    s.move_status = Moving(o_.move_ms + o_.settle_ms) ? drivers::MoveStatus::kMoving
                                                      : drivers::MoveStatus::kIdle;
    s.received_at = drivers::Clock::now();
    return s;
  }
  const std::string& id() const { return id_; }
  const FakeCameraOptions& options() const { return o_; }
  // What the head sees: a uniform grey whose level follows the pointing (distinct stations
  // look different, a head at rest looks the same from frame to frame).
  int ViewLevel() {
    std::lock_guard lock(mu_);
    const drivers::PtzPosition p = Current();
    const long code = std::lround(3.0 * p.pan_deg + 5.0 * p.tilt_deg + 100.0 * p.zoom);
    return 40 + static_cast<int>(((code % 170) + 170) % 170);
  }

 private:
  bool Moving(int for_ms) const {
    return drivers::Clock::now() - move_start_ < std::chrono::milliseconds(for_ms);
  }
  drivers::PtzPosition Current() const {
    if (!Moving(o_.move_ms)) return target_;
    double f =
        std::chrono::duration<double, std::milli>(drivers::Clock::now() - move_start_).count() /
        std::max(1, o_.move_ms);
    return {from_.pan_deg + f * (target_.pan_deg - from_.pan_deg),
            from_.tilt_deg + f * (target_.tilt_deg - from_.tilt_deg),
            from_.zoom + f * (target_.zoom - from_.zoom)};
  }

  std::string id_;
  FakeCameraOptions o_;
  std::mutex mu_;
  int moves_ = 0;
  drivers::PtzPosition from_, target_;
  drivers::Clock::time_point move_start_{};
};

namespace {

class FakePtz : public drivers::PtzDriver {
 public:
  explicit FakePtz(std::shared_ptr<FakeCameraState> s) : s_(std::move(s)) {}
  const std::string& camera_id() const override { return s_->id(); }
  drivers::Capabilities capabilities() const override {
    drivers::Capabilities c;
    c.absolute_move = c.move_status = c.position_readback = c.stream = true;
    return c;
  }
  void Connect() override { s_->Check("Connect"); }
  drivers::PtzStatus GetStatus() override { return s_->Status(); }
  void AbsoluteMove(const drivers::PtzPosition& target, double) override { s_->Move(target); }
  void Stop() override {}
  std::vector<drivers::Preset> GetPresets() override { return {}; }
  void GotoPreset(const std::string& token, double) override {
    throw drivers::DriverError(drivers::ErrorKind::kUnsupported, s_->id(), "GotoPreset",
                               "fake camera has no preset " + token);
  }
  std::string SetPreset(const std::string&) override {
    throw drivers::DriverError(drivers::ErrorKind::kUnsupported, s_->id(), "SetPreset",
                               "no presets");
  }

 private:
  std::shared_ptr<FakeCameraState> s_;
};

class FakeFrames : public drivers::FrameSource {
 public:
  explicit FakeFrames(std::shared_ptr<FakeCameraState> s) : s_(std::move(s)) {}
  const std::string& camera_id() const override { return s_->id(); }
  void Start() override {}
  void Stop() override {}
  std::optional<drivers::Frame> Latest() const override { return last_; }
  std::optional<drivers::Frame> FrameAfter(drivers::Clock::time_point t,
                                           std::chrono::milliseconds timeout) override {
    try {
      s_->Check("FrameAfter");
    } catch (const drivers::DriverError&) {
      std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(200)));
      return std::nullopt;
    }
    // A 25 fps stream running since the camera was made: the first frame captured after both t
    // and now arrives on the next 40 ms tick (on average half a period, as from a real stream).
    constexpr auto kPeriod = std::chrono::milliseconds(40);
    const auto after = std::max(t, drivers::Clock::now());
    const auto ticks = (after - epoch_) / kPeriod + 1;
    const auto due = epoch_ + ticks * kPeriod;
    if (due - drivers::Clock::now() > timeout) {
      std::this_thread::sleep_for(timeout);
      return std::nullopt;
    }
    std::this_thread::sleep_until(due);
    drivers::Frame f;
    const int level = s_->ViewLevel();
    if (view_.empty() || level != view_level_) {
      view_ = cv::Mat(s_->options().height, s_->options().width, CV_8UC3, cv::Scalar::all(level));
      view_level_ = level;
    }
    f.image = view_;  // never written to: frames can share it (a decoder fills its own buffers)
    f.captured_at = drivers::Clock::now();
    f.sequence = ++sequence_;
    last_ = f;
    return f;
  }
  drivers::FrameSourceHealth Health() const override {
    drivers::FrameSourceHealth h;
    h.connected = true;
    h.frames = sequence_;
    if (last_) h.last_frame_at = last_->captured_at;
    return h;
  }

 private:
  std::shared_ptr<FakeCameraState> s_;
  cv::Mat view_;  // the current view's image, shared by its frames
  int view_level_ = -1;
  std::optional<drivers::Frame> last_;
  std::uint64_t sequence_ = 0;
  drivers::Clock::time_point epoch_ = drivers::Clock::now();
};

}  // namespace

FakeCamera MakeFakeCamera(const std::string& camera_id, const FakeCameraOptions& options) {
  auto state = std::make_shared<FakeCameraState>(camera_id, options);
  return {std::make_unique<FakePtz>(state), std::make_unique<FakeFrames>(state)};
}

}  // namespace icewatch::daemon
