#include "drivers/threaded_frame_source.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>

namespace icewatch::drivers {
namespace {

using namespace std::chrono_literals;

// A synthetic camera: fails to open `open_failures` times, then delivers `frames_per_session`
// changing frames (every 10 ms) and ends the session; `frozen` repeats one image.
class FakeSource : public ThreadedFrameSource {
 public:
  FakeSource(FrameWatchOptions o, int open_failures, int frames_per_session, bool frozen)
      : ThreadedFrameSource("fake", "fake://", o),
        open_failures_(open_failures),
        frames_per_session_(frames_per_session),
        frozen_(frozen) {}
  ~FakeSource() override { Stop(); }
  std::atomic<int> opens{0};

 protected:
  void Open() override {
    ++opens;
    if (open_failures_-- > 0) throw std::runtime_error("connection refused");
    session_frames_ = 0;
  }
  bool Read(cv::Mat* bgr) override {
    std::this_thread::sleep_for(10ms);
    if (frames_per_session_ >= 0 && session_frames_ >= frames_per_session_) return false;
    ++session_frames_;
    ++counter_;
    *bgr = cv::Mat(36, 64, CV_8UC3, cv::Scalar::all(frozen_ ? 100 : (counter_ * 37) % 256));
    return true;
  }
  void Close() override {}

 private:
  int open_failures_;
  int frames_per_session_;
  bool frozen_;
  int session_frames_ = 0;
  int counter_ = 0;
};

FrameWatchOptions Fast() {
  FrameWatchOptions o;
  o.stall_after = 200ms;
  o.frozen_after = 150ms;
  o.reconnect.initial_backoff = 20ms;
  o.reconnect.max_backoff = 80ms;
  return o;
}

TEST(Backoff, DoublesCapsAndJitters) {
  ReconnectOptions o;
  o.initial_backoff = 100ms;
  o.max_backoff = 1000ms;
  o.jitter = 0.0;
  std::mt19937 rng(7);
  EXPECT_EQ(BackoffDelay(0, o, rng), 100ms);
  EXPECT_EQ(BackoffDelay(3, o, rng), 800ms);
  EXPECT_EQ(BackoffDelay(10, o, rng), 1000ms);
  o.jitter = 0.2;
  bool varied = false;
  const auto first = BackoffDelay(2, o, rng);
  for (int i = 0; i < 50; ++i) {
    const auto d = BackoffDelay(2, o, rng);
    EXPECT_GE(d, 320ms);
    EXPECT_LE(d, 480ms);
    varied |= d != first;
  }
  EXPECT_TRUE(varied);
}

TEST(ThreadedFrameSource, RetriesOpenWithBackoffThenDeliversFreshFrames) {
  FakeSource source(Fast(), /*open_failures=*/3, /*frames_per_session=*/-1, false);
  source.Start();
  const auto t = Clock::now();
  const auto frame = source.FrameAfter(t, 2000ms);
  ASSERT_TRUE(frame);
  EXPECT_GT(frame->captured_at, t);
  EXPECT_EQ(source.opens.load(), 4);
  const auto next = source.FrameAfter(frame->captured_at, 1000ms);
  ASSERT_TRUE(next);
  EXPECT_GT(next->sequence, frame->sequence);
  const auto h = source.Health();
  EXPECT_TRUE(h.connected);
  EXPECT_FALSE(h.stalled);
  EXPECT_EQ(h.last_error, "connection refused");
  source.Stop();
}

TEST(ThreadedFrameSource, ReconnectsWhenTheStreamEnds) {
  FakeSource source(Fast(), 0, /*frames_per_session=*/5, false);
  source.Start();
  std::this_thread::sleep_for(600ms);
  const auto h = source.Health();
  EXPECT_GE(h.reconnects, 2u);
  EXPECT_GE(h.frames, 10u);
  EXPECT_EQ(h.last_error, "read failed or timed out");
}

TEST(ThreadedFrameSource, DetectsAFrozenStreamAndReconnects) {
  FakeSource source(Fast(), 0, -1, /*frozen=*/true);
  source.Start();
  std::this_thread::sleep_for(500ms);
  const auto h = source.Health();
  EXPECT_GE(h.reconnects, 1u);
  EXPECT_EQ(h.last_error, "stream frozen");
}

TEST(ThreadedFrameSource, FrameAfterTimesOutWhenNothingArrives) {
  FakeSource source(Fast(), /*open_failures=*/1000000, 0, false);
  source.Start();
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(source.FrameAfter(Clock::now(), 150ms));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 1000ms);
  std::this_thread::sleep_for(250ms);
  EXPECT_TRUE(source.Health().stalled);
  EXPECT_FALSE(source.Health().connected);
}

TEST(RedactUrl, DropsCredentials) {
  EXPECT_EQ(RedactUrl("rtsp://admin:pw@10.0.0.1:554/s"), "rtsp://10.0.0.1:554/s");
  EXPECT_EQ(RedactUrl("rtsp://10.0.0.1/s@x"), "rtsp://10.0.0.1/s@x");
}

}  // namespace
}  // namespace icewatch::drivers
